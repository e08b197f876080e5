# module sim: to be written
