//! LAMMPS text dumps: read (columns found by name) and atomic write.
