# tests for registration: to be written
