//! A map file by its extension: gpc's TOML, a ROS map_server YAML or a BARN JSON world. Here,
//! not in `map.rs`, because the ROS loader builds on `map.rs` (which so needs nothing of it).

use super::map::{Map, MapError};
use super::ros::load_ros_map;
use std::path::Path;

impl Map {
    /// Loads a map, dispatching on the extension: `.toml` (gpc format), `.yaml`/`.yml` (ROS
    /// map_server, with a `<name>.toml` side file for start and goal) or `.json` (BARN).
    pub fn load(path: impl AsRef<Path>) -> Result<Map, MapError> {
        let path = path.as_ref();
        match path.extension().and_then(|e| e.to_str()) {
            Some("toml") => Map::from_toml_file(path),
            Some("yaml") | Some("yml") => load_ros_map(path, None),
            Some("json") => Map::from_barn_file(path),
            _ => Err(MapError::UnknownFormat {
                path: path.display().to_string(),
            }),
        }
    }
}
