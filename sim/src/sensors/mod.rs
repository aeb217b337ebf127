//! Sensors: the scene they see (`world`, made of the `primitives`: ground cells and prisms,
//! with its street furniture from `props`), the shared
//! 2.5D column ray caster (`cast`, with a camera column's rays cast at once in `column_hits`
//! and the camera's prisms binned by image column in `column_bins`), the spinning LiDAR
//! (`lidar`), the TransFuser++ BEV
//! histogram (`bev`), its BEV semantic label (`bev_semantic`), the camera (`camera`), the
//! shapes road users are drawn with (`shapes`) and the episode's sun, sky and palettes
//! (`look`).
//!
//! The world is 2.5D: a flat ground (road, bike lanes, markings, sidewalks, tracks, ground)
//! and vertical prisms (vehicles and pedestrians of a few prisms each, buildings, poles, lamps). Both the LiDAR and the level
//! pinhole camera cast rays in vertical fans: every ray of one LiDAR column or one image column
//! shares its horizontal direction, so the footprint intersections are computed once per column
//! and each ray only compares heights.

pub mod bev;
pub mod bev_semantic;
pub mod camera;
pub mod cast;
pub mod column_bins;
pub mod column_hits;
pub mod lidar;
pub mod look;
pub mod primitives;
pub mod props;
pub mod rig;
pub mod shapes;
pub mod world;
