# module pipeline: to be written
