# tests for pipeline: to be written
