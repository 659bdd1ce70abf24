//! File formats: LAMMPS text dumps (targets, snapshots) and binary checkpoints.

pub mod checkpoint;
pub mod dump;
