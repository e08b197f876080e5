# CLI: to be written
