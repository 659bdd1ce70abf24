//! Versioned, checksummed binary checkpoints (grains, contact history, step).
