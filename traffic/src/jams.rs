//! Jams that never clear: SUMO's background traffic can lock itself (a vehicle that waits
//! inside a junction for an exit that a queue fills, queues that wait on each other round a
//! block), and then everything behind stands for good, the ego too (SUMO's own remedy,
//! teleporting after 300 s, is off: `--time-to-teleport -1`). So a background vehicle that
//! has stood for [`JAM_STANDING_S`] ([`JUNCTION_STANDING_S`] inside a junction, where it
//! blocks every crossing way) with no red or yellow light next on its way, and that is
//! not queued behind the ego, is removed; the fleet's upkeep then adds a new one away from the
//! ego. A background person who has stood for [`PERSON_STANDING_S`] (longer than any
//! signal's red) is removed the same way. The ego is never moved or removed.

use crate::background::BACKGROUND_PREFIX;
use crate::error::Result;
use crate::pedestrians::PEDESTRIAN_PREFIX;
use crate::sumo::Sumo;

/// A background vehicle standing this long, not at a red light, is in a jam, s.
pub const JAM_STANDING_S: f64 = 40.0;
/// A background vehicle standing this long inside a junction blocks it, s (a left turner
/// waiting for a gap in oncoming traffic waits there too, but rarely this long).
pub const JUNCTION_STANDING_S: f64 = 20.0;
/// A background person standing this long is stuck, s.
pub const PERSON_STANDING_S: f64 = 120.0;

/// The removals of one episode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct JamClearing {
    pub vehicles_removed: u64,
    pub persons_removed: u64,
}

impl JamClearing {
    /// Removes the background vehicles and persons that stand in a jam; `ego_id` is never
    /// touched, nor the vehicles queued behind it.
    pub fn clear(&mut self, sumo: &mut Sumo, ego_id: &str) -> Result<()> {
        for id in sumo.vehicles_standing(
            BACKGROUND_PREFIX,
            JAM_STANDING_S,
            JUNCTION_STANDING_S,
            ego_id,
        )? {
            sumo.remove_vehicle(&id)?;
            self.vehicles_removed += 1;
        }
        for id in sumo.persons_standing(PEDESTRIAN_PREFIX, PERSON_STANDING_S)? {
            sumo.remove_person(&id)?;
            self.persons_removed += 1;
        }
        Ok(())
    }
}
