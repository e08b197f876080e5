# examples: to be written
