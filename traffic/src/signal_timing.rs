//! Signal timing of generated towns, closer to CARLA's towns than SUMO's defaults: a 40 s cycle
//! (17 s green and 3 s yellow per direction; SUMO's default is 90 s) and every junction's program
//! shifted by its own offset, seeded by the town's name, so the lights of a grid are not all in
//! step. With 90 s cycles in step a 200 m route was 70 % waiting (the quick catalogue run's
//! samples stood still 70 % of the time), which is not what a driving policy should learn from.

/// The cycle of every generated town's signals, s.
pub const CYCLE_S: u64 = 40;

/// netgenerate's option for the cycle.
pub fn netgenerate_args() -> Vec<String> {
    vec![format!("--tls.cycle.time={CYCLE_S}")]
}

/// The network text with each `<tlLogic>`'s offset set to a whole number of seconds in
/// `[0, CYCLE_S)` drawn from `seed` and the signal's id (deterministic; other text unchanged).
pub fn stagger_offsets(net_xml: &str, seed: u64) -> String {
    let mut out = String::with_capacity(net_xml.len());
    let mut rest = net_xml;
    while let Some(start) = rest.find("<tlLogic ") {
        let tag_end = rest[start..].find('>').map_or(rest.len(), |e| start + e);
        let tag = &rest[start..tag_end];
        out.push_str(&rest[..start]);
        match (attribute(tag, "id"), tag.find(" offset=\"")) {
            (Some(id), Some(at)) => {
                let value_start = at + " offset=\"".len();
                let value_end = tag[value_start..]
                    .find('"')
                    .map_or(tag.len(), |e| value_start + e);
                out.push_str(&tag[..value_start]);
                out.push_str(&offset_s(seed, id).to_string());
                out.push_str(&tag[value_end..]);
            }
            _ => out.push_str(tag),
        }
        rest = &rest[tag_end..];
    }
    out.push_str(rest);
    out
}

/// A signal's offset, s.
pub fn offset_s(seed: u64, tls_id: &str) -> u64 {
    let h = tls_id.bytes().fold(seed ^ 0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    // FNV leaves the last bytes poorly mixed: finish with splitmix64's mixer.
    let mut z = h.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) % CYCLE_S
}

fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = tag[start..].find('"')? + start;
    Some(&tag[start..end])
}

#[cfg(test)]
mod tests {
    use super::*;

    const NET: &str = r#"<net>
    <tlLogic id="A0" type="static" programID="0" offset="0">
        <phase duration="17" state="GGrr"/>
    </tlLogic>
    <tlLogic id="B1" type="static" programID="0" offset="0">
        <phase duration="17" state="GGrr"/>
    </tlLogic>
    <junction id="offset" type="priority"/>
</net>"#;

    #[test]
    fn each_signal_gets_its_own_offset_and_nothing_else_changes() {
        let out = stagger_offsets(NET, 7);
        let (a, b) = (offset_s(7, "A0"), offset_s(7, "B1"));
        assert!(a < CYCLE_S && b < CYCLE_S);
        assert!(out.contains(&format!(
            r#"<tlLogic id="A0" type="static" programID="0" offset="{a}">"#
        )));
        assert!(out.contains(&format!(
            r#"<tlLogic id="B1" type="static" programID="0" offset="{b}">"#
        )));
        // Only the two offsets differ.
        let strip = |s: &str| {
            s.replace(&format!("offset=\"{a}\""), "")
                .replace(&format!("offset=\"{b}\""), "")
                .replace("offset=\"0\"", "")
        };
        assert_eq!(strip(&out), strip(NET));
        assert!(out.contains(r#"<junction id="offset" type="priority"/>"#));
        // Deterministic, and another town's seed shifts them differently.
        assert_eq!(stagger_offsets(NET, 7), out);
        let spread: std::collections::BTreeSet<u64> =
            (0..40).map(|i| offset_s(7, &format!("J{i}"))).collect();
        assert!(spread.len() > 15, "{spread:?}");
    }
}
