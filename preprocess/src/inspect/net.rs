//! The road map of an episode from its attached SUMO network: lane centre-lines and junction
//! outlines in the world frame, for drawing.

use quick_xml::Reader;
use quick_xml::events::Event;

/// Polylines of a network, world frame, metres.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RoadLines {
    /// Centre-lines of the driving lanes (internal junction lanes left out).
    pub lanes: Vec<Vec<[f32; 2]>>,
    /// Closed junction outlines.
    pub junctions: Vec<Vec<[f32; 2]>>,
}

/// Why an episode's attached network cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    #[error("the attached network at byte {position}")]
    Xml {
        position: u64,
        #[source]
        source: quick_xml::Error,
    },
    #[error("the attached network has a bad shape point {0:?}")]
    ShapePoint(String),
}

/// Reads lane and junction shapes from a `.net.xml` document.
pub fn road_lines(xml: &[u8]) -> Result<RoadLines, NetError> {
    let mut reader = Reader::from_reader(xml);
    let mut lines = RoadLines::default();
    let mut buf = Vec::new();
    let mut in_internal_edge = false;
    loop {
        let position = reader.buffer_position();
        let event = reader
            .read_event_into(&mut buf)
            .map_err(|source| NetError::Xml { position, source })?;
        match &event {
            Event::Start(e) | Event::Empty(e) => {
                let attr = |name: &[u8]| -> Option<String> {
                    e.attributes()
                        .flatten()
                        .find(|a| a.key.as_ref() == name)
                        .map(|a| String::from_utf8_lossy(&a.value).into_owned())
                };
                match e.name().as_ref() {
                    b"edge" => {
                        in_internal_edge = attr(b"function").as_deref() == Some("internal");
                    }
                    b"lane" if !in_internal_edge => {
                        if let Some(shape) = attr(b"shape") {
                            lines.lanes.push(parse_shape(&shape)?);
                        }
                    }
                    b"junction" if attr(b"type").as_deref() != Some("internal") => {
                        if let Some(shape) = attr(b"shape") {
                            let mut outline = parse_shape(&shape)?;
                            if let Some(first) = outline.first().copied() {
                                outline.push(first);
                            }
                            lines.junctions.push(outline);
                        }
                    }
                    _ => {}
                }
            }
            Event::End(e) if e.name().as_ref() == b"edge" => in_internal_edge = false,
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    Ok(lines)
}

/// SUMO's `x,y[,z] x,y[,z] ...`.
fn parse_shape(shape: &str) -> Result<Vec<[f32; 2]>, NetError> {
    shape
        .split_whitespace()
        .map(|point| {
            let mut xy = point.split(',').map(str::parse::<f32>);
            match (xy.next(), xy.next()) {
                (Some(Ok(x)), Some(Ok(y))) => Ok([x, y]),
                _ => Err(NetError::ShapePoint(point.to_owned())),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_lanes_and_junctions_but_not_internal_lanes() {
        let xml = br#"<net>
  <edge id=":J0_0" function="internal"><lane id=":J0_0_0" shape="0,0 1,1"/></edge>
  <edge id="E0" from="J0" to="J1"><lane id="E0_0" shape="0.0,1.6 100.0,1.6"/>
    <lane id="E0_1" shape="0.0,4.8 100.0,4.8,0.0"/></edge>
  <junction id="J0" type="priority" shape="0,0 2,0 2,2"/>
  <junction id=":J0_w0" type="internal" shape="5,5 6,6"/>
</net>"#;
        let lines = road_lines(xml).unwrap();
        assert_eq!(
            lines.lanes,
            vec![
                vec![[0.0, 1.6], [100.0, 1.6]],
                vec![[0.0, 4.8], [100.0, 4.8]]
            ]
        );
        assert_eq!(
            lines.junctions,
            vec![vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 0.0]]]
        );
    }

    #[test]
    fn a_bad_shape_is_an_error() {
        let err = road_lines(br#"<net><edge id="E"><lane shape="1,x"/></edge></net>"#).unwrap_err();
        assert!(
            matches!(&err, NetError::ShapePoint(p) if p == "1,x"),
            "{err:?}"
        );
        assert!(err.to_string().contains("\"1,x\""), "{err}");
    }
}
