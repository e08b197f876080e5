#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace raslam::tool {

/// A minimal streaming JSON writer for the run report: objects, arrays, numbers, strings.
/// The caller nests correctly; commas are placed here.
class JsonWriter {
 public:
  JsonWriter& BeginObject(const char* key = nullptr) { return Open(key, '{'); }
  JsonWriter& EndObject() { return Close('}'); }
  JsonWriter& BeginArray(const char* key = nullptr) { return Open(key, '['); }
  JsonWriter& EndArray() { return Close(']'); }

  JsonWriter& Field(const char* key, const std::string& value) {
    Key(key);
    Quote(value);
    return *this;
  }
  JsonWriter& Field(const char* key, const char* value) { return Field(key, std::string(value)); }
  JsonWriter& Field(const char* key, double value) {
    Key(key);
    Number(value);
    return *this;
  }
  JsonWriter& Field(const char* key, std::size_t value) {
    Key(key);
    out_ += std::to_string(value);
    return *this;
  }
  JsonWriter& Field(const char* key, bool value) {
    Key(key);
    out_ += value ? "true" : "false";
    return *this;
  }

  std::string str() const { return out_ + "\n"; }

 private:
  JsonWriter& Open(const char* key, char bracket) {
    Key(key);
    out_ += bracket;
    first_ = true;
    ++depth_;
    return *this;
  }
  JsonWriter& Close(char bracket) {
    --depth_;
    out_ += '\n';
    out_.append(2 * depth_, ' ');
    out_ += bracket;
    first_ = false;
    return *this;
  }
  void Key(const char* key) {
    if (depth_ > 0) {
      if (!first_) out_ += ',';
      out_ += '\n';
      out_.append(2 * depth_, ' ');
    }
    first_ = false;
    if (key != nullptr) {
      Quote(key);
      out_ += ": ";
    }
  }
  void Number(double value) {
    if (!std::isfinite(value)) {
      out_ += "null";
      return;
    }
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.10g", value);
    out_ += buffer;
  }
  void Quote(const std::string& text) {
    out_ += '"';
    for (const char c : text) {
      switch (c) {
        case '"':
          out_ += "\\\"";
          break;
        case '\\':
          out_ += "\\\\";
          break;
        case '\n':
          out_ += "\\n";
          break;
        case '\t':
          out_ += "\\t";
          break;
        default:
          if (static_cast<unsigned char>(c) < 0x20) {
            char buffer[8];
            std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
            out_ += buffer;
          } else {
            out_ += c;
          }
      }
    }
    out_ += '"';
  }

  std::string out_;
  int depth_ = 0;
  bool first_ = true;
};

}  // namespace raslam::tool
