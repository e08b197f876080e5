# tests for sim: to be written
