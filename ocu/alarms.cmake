# (filled in by its work package)
