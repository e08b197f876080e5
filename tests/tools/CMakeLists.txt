# tests for tools: to be written
