// obs_to_sf — rewrites an "observations-only" rawlog of carmen2rawlog (an ODOMETRY observation
// before every FLASER scan) into the action/sensory-frame rawlog that rbpf-slam reads: one
// CActionRobotMovement2D (the odometry increment since the previous scan, MRPT's default motion
// model) and one CSensoryFrame holding the scan, per scan. The first scan gets a zero increment.
//
// usage: obs_to_sf IN.rawlog OUT.rawlog; prints the number of frames written.
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CRawlog.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>

#include <cstdio>
#include <exception>
#include <optional>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: obs_to_sf IN.rawlog OUT.rawlog\n");
    return 2;
  }
  try {
    mrpt::io::CFileGZInputStream in(argv[1]);
    mrpt::io::CFileGZOutputStream out(argv[2]);
    auto in_archive = mrpt::serialization::archiveFrom(in);
    auto out_archive = mrpt::serialization::archiveFrom(out);

    std::optional<mrpt::poses::CPose2D> odometry_at_last_scan;
    std::optional<mrpt::poses::CPose2D> odometry;
    size_t frames = 0;
    size_t index = 0;
    for (;;) {
      mrpt::obs::CActionCollection::Ptr actions;
      mrpt::obs::CSensoryFrame::Ptr frame;
      mrpt::obs::CObservation::Ptr observation;
      if (!mrpt::obs::CRawlog::getActionObservationPairOrObservation(in_archive, actions, frame, observation, index))
        break;
      if (!observation) {
        std::fprintf(stderr, "obs_to_sf: %s is not an observations-only rawlog\n", argv[1]);
        return 1;
      }
      if (auto odo = std::dynamic_pointer_cast<mrpt::obs::CObservationOdometry>(observation)) {
        odometry = odo->odometry;
        continue;
      }
      auto scan = std::dynamic_pointer_cast<mrpt::obs::CObservation2DRangeScan>(observation);
      if (!scan) continue;
      if (!odometry) {
        std::fprintf(stderr, "obs_to_sf: scan %zu has no odometry before it\n", frames);
        return 1;
      }
      const mrpt::poses::CPose2D increment =
          odometry_at_last_scan ? *odometry - *odometry_at_last_scan : mrpt::poses::CPose2D();
      odometry_at_last_scan = odometry;

      mrpt::obs::CActionRobotMovement2D movement;
      movement.computeFromOdometry(increment, mrpt::obs::CActionRobotMovement2D::TMotionModelOptions());
      movement.timestamp = scan->timestamp;
      mrpt::obs::CActionCollection out_actions;
      out_actions.insert(movement);
      mrpt::obs::CSensoryFrame out_frame;
      out_frame.insert(scan);
      out_archive << out_actions << out_frame;
      ++frames;
    }
    std::printf("%zu\n", frames);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "obs_to_sf: %s\n", e.what());
    return 1;
  }
}
