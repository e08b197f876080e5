# module io: to be written
