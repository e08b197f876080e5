# tests for eval: to be written
