//! Speed limits of generated towns: netgenerate gives every road the same limit, a real town
//! does not. Roads are grouped into streets (an edge, its opposite direction and the edges
//! that continue it straight on through junctions), and each street gets one urban limit
//! between 30 and 80 km/h, the same for every generation of the same town.

use std::collections::BTreeMap;

use quick_xml::Reader;
use quick_xml::events::Event;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// The limits streets are given, km/h, dealt out in turn after a seeded shuffle of the
/// streets: half the streets at 40-50 km/h, the rest residential (30) or arterial (60-80).
pub const STREET_LIMITS_KMH: [f64; 7] = [30.0, 40.0, 50.0, 50.0, 60.0, 70.0, 80.0];

/// Edges continuing each other through a junction with less than this change of heading
/// belong to one street.
const STRAIGHT_ON_DEG: f64 = 30.0;

/// A network's non-internal edges and junction positions, as read from a `.net.xml`.
#[derive(Debug, Default)]
pub struct NetOutline {
    /// id -> (from junction, to junction)
    pub edges: BTreeMap<String, (String, String)>,
    /// id -> (x, y)
    pub junctions: BTreeMap<String, (f64, f64)>,
}

/// Reads the edges and junctions of a SUMO network's text.
pub fn outline(net_xml: &str) -> Result<NetOutline, quick_xml::Error> {
    let mut reader = Reader::from_str(net_xml);
    let mut out = NetOutline::default();
    loop {
        match reader.read_event()? {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) => {
                let attr = |name: &[u8]| attribute(&e, name);
                match e.name().as_ref() {
                    b"edge" if attr(b"function").is_none() => {
                        if let (Some(id), Some(from), Some(to)) =
                            (attr(b"id"), attr(b"from"), attr(b"to"))
                        {
                            out.edges.insert(id, (from, to));
                        }
                    }
                    b"junction" => {
                        let coordinate = |name: &[u8]| attr(name).and_then(|v| v.parse().ok());
                        if let (Some(id), Some(x), Some(y)) =
                            (attr(b"id"), coordinate(b"x"), coordinate(b"y"))
                        {
                            out.junctions.insert(id, (x, y));
                        }
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    Ok(out)
}

/// The value of an XML element's attribute, if it has it.
pub(crate) fn attribute(e: &quick_xml::events::BytesStart<'_>, name: &[u8]) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.as_ref() == name)
        .map(|a| String::from_utf8_lossy(&a.value).into_owned())
}

/// Union-find over edge indices.
struct Streets(Vec<usize>);

impl Streets {
    fn root(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }
    fn join(&mut self, a: usize, b: usize) {
        let (a, b) = (self.root(a), self.root(b));
        self.0[a.max(b)] = a.min(b);
    }
}

/// The speed limit of every edge, m/s, keyed by edge id. `seed` picks which street gets which
/// limit.
pub fn street_limits_mps(net: &NetOutline, seed: u64) -> BTreeMap<String, f64> {
    let ids: Vec<&String> = net.edges.keys().collect();
    let index: BTreeMap<&str, usize> = ids
        .iter()
        .enumerate()
        .map(|(i, id)| (id.as_str(), i))
        .collect();
    let heading = |from: &str, to: &str| -> Option<f64> {
        let (a, b) = (net.junctions.get(from)?, net.junctions.get(to)?);
        Some((b.1 - a.1).atan2(b.0 - a.0))
    };
    let mut streets = Streets((0..ids.len()).collect());
    for (i, id) in ids.iter().enumerate() {
        let (from, to) = &net.edges[*id];
        // The opposite direction of the same road.
        for (j, other) in ids.iter().enumerate() {
            let (f, t) = &net.edges[*other];
            if f == to && t == from {
                streets.join(i, j);
            }
        }
        // The edge that continues this one most nearly straight on.
        let Some(h_in) = heading(from, to) else {
            continue;
        };
        let straight_on = net
            .edges
            .iter()
            .filter(|(_, (f, t))| f == to && t != from)
            .filter_map(|(other, (f, t))| {
                let turn = (heading(f, t)? - h_in + std::f64::consts::PI)
                    .rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                Some((turn.abs(), other))
            })
            .filter(|(turn, _)| turn.to_degrees() < STRAIGHT_ON_DEG)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, other)) = straight_on {
            streets.join(i, index[other.as_str()]);
        }
    }
    let mut roots: Vec<usize> = (0..ids.len()).map(|i| streets.root(i)).collect();
    let mut distinct = roots.clone();
    distinct.sort_unstable();
    distinct.dedup();
    distinct.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    let limit_of: BTreeMap<usize, f64> = distinct
        .iter()
        .enumerate()
        .map(|(k, &root)| (root, STREET_LIMITS_KMH[k % STREET_LIMITS_KMH.len()] / 3.6))
        .collect();
    roots
        .drain(..)
        .zip(ids)
        .map(|(root, id)| (id.clone(), limit_of[&root]))
        .collect()
}

/// A netconvert edge file that sets these limits (for patching a network).
pub fn edge_patch_xml(limits: &BTreeMap<String, f64>) -> String {
    let mut xml = String::from("<edges>\n");
    for (id, speed_mps) in limits {
        let id = id
            .replace('&', "&amp;")
            .replace('"', "&quot;")
            .replace('<', "&lt;");
        xml.push_str(&format!(
            "    <edge id=\"{id}\" speed=\"{speed_mps:.2}\"/>\n"
        ));
    }
    xml.push_str("</edges>\n");
    xml
}

/// A stable 64-bit hash of a town's name (FNV-1a), the seed of its street limits.
pub fn seed_of(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plus-shaped crossing C with arms N, E, S, W (two-way), and a kinked street W-C-N'
    /// would not be straight: here the arms are straight through C.
    fn plus() -> NetOutline {
        let mut net = NetOutline::default();
        for (id, x, y) in [
            ("C", 0.0, 0.0),
            ("N", 0.0, 100.0),
            ("S", 0.0, -100.0),
            ("E", 100.0, 0.0),
            ("W", -100.0, 0.0),
        ] {
            net.junctions.insert(id.into(), (x, y));
        }
        for arm in ["N", "S", "E", "W"] {
            net.edges
                .insert(format!("C{arm}"), ("C".into(), arm.into()));
            net.edges
                .insert(format!("{arm}C"), (arm.into(), "C".into()));
        }
        net
    }

    #[test]
    fn a_straight_road_through_a_crossing_is_one_street_and_the_crossing_road_another() {
        let net = plus();
        let limits = street_limits_mps(&net, 7);
        // North-south is one street (both directions), east-west the other.
        let ns: Vec<f64> = ["CN", "NC", "CS", "SC"]
            .iter()
            .map(|e| limits[*e])
            .collect();
        let ew: Vec<f64> = ["CE", "EC", "CW", "WC"]
            .iter()
            .map(|e| limits[*e])
            .collect();
        assert!(ns.iter().all(|v| *v == ns[0]), "{ns:?}");
        assert!(ew.iter().all(|v| *v == ew[0]), "{ew:?}");
        // Two streets get the first two limits of the table, in some order.
        let mut two = [ns[0] * 3.6, ew[0] * 3.6];
        two.sort_by(f64::total_cmp);
        assert!(
            (two[0] - 30.0).abs() < 1e-9 && (two[1] - 40.0).abs() < 1e-9,
            "{two:?}"
        );
    }

    #[test]
    fn the_limits_are_the_same_for_the_same_seed() {
        let net = plus();
        assert_eq!(street_limits_mps(&net, 3), street_limits_mps(&net, 3));
    }

    #[test]
    fn the_outline_reads_edges_but_not_internal_ones() {
        let xml = r#"<net><edge id=":C_0" function="internal"><lane id=":C_0_0"/></edge>
            <edge id="CN" from="C" to="N" priority="-1"><lane id="CN_0" speed="13.89"/></edge>
            <junction id="C" x="0.00" y="1.50"/><junction id="N" x="0" y="100"/></net>"#;
        let net = outline(xml).unwrap();
        assert_eq!(net.edges.len(), 1);
        assert_eq!(net.edges["CN"], ("C".to_owned(), "N".to_owned()));
        assert_eq!(net.junctions["C"], (0.0, 1.5));
    }

    #[test]
    fn the_patch_sets_each_edge_speed() {
        let limits = BTreeMap::from([("A0A1".to_owned(), 50.0 / 3.6)]);
        assert_eq!(
            edge_patch_xml(&limits),
            "<edges>\n    <edge id=\"A0A1\" speed=\"13.89\"/>\n</edges>\n"
        );
    }
}
