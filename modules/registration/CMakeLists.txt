# module registration: to be written
