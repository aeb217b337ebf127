//! Parking lanes cut off at junctions. netconvert links a generated town's parking lanes
//! (`PARKING_CLASS` only) through every junction, to the next parking lane and to driving
//! lanes (which allow every class). No vehicle of that class ever drives, but each such link
//! is a foe SUMO checks for every vehicle crossing the junction: on the default town they were
//! 192 of 528 connections and a fifth of SUMO's step. The lanes stay as they are (width,
//! sidewalks and crossings beside them); only their connections are deleted, with a
//! netconvert connection file.

use std::collections::BTreeSet;

use quick_xml::Reader;
use quick_xml::events::Event;

use crate::speed_limits::attribute;
use mvdata_sim::road_map::PARKING_CLASS;

/// A netconvert connection file deleting every connection from or to a parking lane of the
/// net `net_xml`.
pub fn deletions_xml(net_xml: &str) -> Result<String, quick_xml::Error> {
    let mut reader = Reader::from_str(net_xml);
    // (edge, lane index) of the parking lanes of the net's non-internal edges.
    let mut parking: BTreeSet<(String, String)> = BTreeSet::new();
    let mut connections: Vec<[String; 4]> = Vec::new();
    let mut edge: Option<String> = None;
    loop {
        let event = reader.read_event()?;
        let (e, opens) = match &event {
            Event::Eof => break,
            Event::End(e) if e.name().as_ref() == b"edge" => {
                edge = None;
                continue;
            }
            Event::Start(e) => (e, true),
            Event::Empty(e) => (e, false),
            _ => continue,
        };
        let attr = |name: &[u8]| attribute(e, name);
        match e.name().as_ref() {
            b"edge" if opens => {
                edge = attr(b"function").is_none().then(|| attr(b"id")).flatten();
            }
            b"lane" => {
                if let (Some(edge), Some(index), Some(PARKING_CLASS)) =
                    (&edge, attr(b"index"), attr(b"allow").as_deref())
                {
                    parking.insert((edge.clone(), index));
                }
            }
            b"connection" => {
                if let (Some(from), Some(to), Some(from_lane), Some(to_lane)) = (
                    attr(b"from"),
                    attr(b"to"),
                    attr(b"fromLane"),
                    attr(b"toLane"),
                ) && !from.starts_with(':')
                {
                    connections.push([from, to, from_lane, to_lane]);
                }
            }
            _ => {}
        }
    }
    let mut xml = String::from("<connections>\n");
    for [from, to, from_lane, to_lane] in &connections {
        if parking.contains(&(from.clone(), from_lane.clone()))
            || parking.contains(&(to.clone(), to_lane.clone()))
        {
            xml.push_str(&format!(
                "    <delete from=\"{from}\" to=\"{to}\" fromLane=\"{from_lane}\" toLane=\"{to_lane}\"/>\n"
            ));
        }
    }
    xml.push_str("</connections>\n");
    Ok(xml)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connections_from_or_to_parking_lanes_are_deleted_and_the_rest_kept() {
        let net = r#"<net>
    <edge id=":J_0" function="internal"><lane id=":J_0_0" index="0" allow="custom1"/></edge>
    <edge id="a" from="1" to="J">
        <lane id="a_0" index="0" allow="pedestrian"/>
        <lane id="a_1" index="1" allow="custom1"/>
        <lane id="a_2" index="2" disallow="pedestrian"/>
    </edge>
    <edge id="b" from="J" to="2">
        <lane id="b_0" index="0" allow="pedestrian"/>
        <lane id="b_1" index="1" allow="custom1"/>
        <lane id="b_2" index="2" disallow="pedestrian"/>
    </edge>
    <connection from="a" to="b" fromLane="1" toLane="1" via=":J_0_0"/>
    <connection from="a" to="b" fromLane="1" toLane="2"/>
    <connection from="a" to="b" fromLane="2" toLane="2"/>
    <connection from="a" to="b" fromLane="2" toLane="1"/>
    <connection from=":J_0" to="b" fromLane="0" toLane="1"/>
</net>"#;
        assert_eq!(
            deletions_xml(net).unwrap(),
            "<connections>\n    <delete from=\"a\" to=\"b\" fromLane=\"1\" toLane=\"1\"/>\n    <delete from=\"a\" to=\"b\" fromLane=\"1\" toLane=\"2\"/>\n    <delete from=\"a\" to=\"b\" fromLane=\"2\" toLane=\"1\"/>\n</connections>\n"
        );
    }
}
