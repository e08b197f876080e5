# tests for io: to be written
