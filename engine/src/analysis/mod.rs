//! Crater and ejecta observables of physics.md §9, from an initial and a final snapshot.
