# module eval: to be written
