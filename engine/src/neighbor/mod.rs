//! Neighbour search: a cell list that feeds a Verlet pair list with a skin (physics.md §4).
//!
//! The pair list holds every pair closer than 2R + h_i + h_j when it was built (h: per-grain
//! half-skins, all skin/2 by default, growing with a grain's speed with the adaptive skins of
//! [`skins`]), each with its contact history and its last loads. It is rebuilt when some grain
//! has moved more than its h since the last build, so no contact can be missed in between.
//! Rebuilds carry every contact history over (pairs are kept sorted by (i, j), so the carry-over
//! is a linear merge).
//!
//! Positions are wrapped into the periodic box on a schedule of their own ([`wrap`]: when the
//! classic uniform-skin list would have searched its cells), so the trajectory, bit for bit,
//! does not depend on the skins the list is kept with.
//!
//! Forces are summed per grain in a fixed order — first the grain's own row (pairs where it is
//! i), then its j-incidence list — so every bit of the result is independent of the thread count.

mod cells;
mod pairs;
pub mod skins;
pub mod wrap;

pub use cells::CellGrid;
pub use pairs::{JLoad, Pair, PairList, SavedList};
pub use skins::SkinPolicy;
pub use wrap::WrapSchedule;
