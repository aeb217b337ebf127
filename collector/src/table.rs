//! What the per-vehicle tables of the commands share (`mvcollect`'s collection, expert
//! evaluation and policy evaluation tables): episodes grouped by vehicle in the order the
//! vehicles first appear, and infractions counted by kind.

use std::collections::BTreeMap;

use mvdata_sim::infractions::Infraction;

/// `items` grouped by their vehicle, the vehicles in the order they first appear.
pub fn by_vehicle<'a, T>(
    items: &'a [T],
    vehicle: impl Fn(&T) -> &str,
) -> Vec<(&'a str, Vec<&'a T>)> {
    let mut order: Vec<&'a str> = Vec::new();
    let mut groups: BTreeMap<&'a str, Vec<&'a T>> = BTreeMap::new();
    for item in items {
        let v: &'a str = vehicle(item);
        if !groups.contains_key(v) {
            order.push(v);
        }
        groups.entry(v).or_default().push(item);
    }
    order
        .into_iter()
        .map(|v| (v, groups.remove(v).unwrap_or_default()))
        .collect()
}

/// The infractions of some episodes counted by kind, as `Kind xN, ...` (kinds in name order;
/// empty when there are none).
pub fn infraction_counts<'a>(infractions: impl IntoIterator<Item = &'a Infraction>) -> Vec<String> {
    let mut kinds: BTreeMap<String, usize> = BTreeMap::new();
    for i in infractions {
        *kinds.entry(format!("{:?}", i.kind)).or_default() += 1;
    }
    kinds.iter().map(|(k, c)| format!("{k} x{c}")).collect()
}
