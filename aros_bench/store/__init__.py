"""Records and the files that hold them, written so that a reader never sees half of one."""
