//! The file's polygon entries, resolved before the scenario is read (issue #14):
//!
//! - `[[obstacles]]` entries with `polygon_km` or `polygon_latlon_deg` (optional `holes_km`
//!   or `holes_latlon_deg`, `name`) become [`Scenario::polygons`];
//! - `[[obstacles]]` entries with `geojson = "file"` or `kml = "file"` (relative to the
//!   scenario) become one zone per polygon of the file (`zone_files.rs`);
//! - `[region]` with `polygon_km` or `polygon_latlon_deg` instead of `x_km` / `y_km` becomes
//!   [`Region::polygon_km`] with its bounding box as `x_km` / `y_km`.
//!
//! Each is checked here with its place in the file named (`obstacles[k].polygon_km`,
//! `obstacles[k].geojson`); latitude and longitude need `[geo]`.
//!
//! [`Scenario::polygons`]: super::Scenario::polygons
//! [`Region::polygon_km`]: super::Region::polygon_km

use super::polygon::PolygonZone;
use super::{Geo, ScenarioError, zone_files};
use crate::geo::LocalFrame;
use std::path::Path;

const KM: &str = "polygon_km";
const LATLON: &str = "polygon_latlon_deg";
const HOLES_KM: &str = "holes_km";
const HOLES_LATLON: &str = "holes_latlon_deg";
const NAME: &str = "name";
const GEOJSON: &str = "geojson";
const KML: &str = "kml";

/// True when the table has an entry this module resolves.
pub(super) fn has_zone_input(table: &toml::Table) -> bool {
    let obstacles = table
        .get("obstacles")
        .and_then(toml::Value::as_array)
        .is_some_and(|a| {
            a.iter().any(|o| {
                o.as_table().is_some_and(|t| {
                    [KM, LATLON, GEOJSON, KML]
                        .iter()
                        .any(|key| t.contains_key(*key))
                })
            })
        });
    let region = table
        .get("region")
        .and_then(toml::Value::as_table)
        .is_some_and(|t| t.contains_key(KM) || t.contains_key(LATLON));
    obstacles || region
}

/// A list of [a, b] number pairs.
fn pairs(raw: &toml::Value) -> Option<Vec<[f64; 2]>> {
    raw.as_array()?
        .iter()
        .map(|p| {
            let p = p.as_array()?;
            let num = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
            match p.as_slice() {
                [x, y] => Some([num(x)?, num(y)?]),
                _ => None,
            }
        })
        .collect()
}

struct Resolver<'a> {
    source_name: &'a str,
    base_dir: &'a Path,
    geo: Option<Geo>,
}

impl Resolver<'_> {
    fn invalid(&self, field: String, value: String, expected: String) -> ScenarioError {
        ScenarioError::Invalid {
            source_name: self.source_name.to_string(),
            field,
            value,
            expected,
        }
    }

    /// The local frame of `[geo]`, or the error that `field` needs one.
    fn frame(&self, field: &str, value: &str) -> Result<LocalFrame, ScenarioError> {
        let Some(g) = &self.geo else {
            return Err(self.invalid(
                field.to_string(),
                value.to_string(),
                "a [geo] table (origin_lat_deg, origin_lon_deg, origin_alt_m) to place latitude and longitude in the local frame".into(),
            ));
        };
        super::validate::geo_origin(g).map_err(|i| self.invalid(i.field, i.value, i.expected))?;
        Ok(LocalFrame::new(g))
    }

    /// A ring of `[x, y]` km, or of `[lat, lon]` degrees converted with `[geo]`.
    fn ring(
        &self,
        field: &str,
        raw: &toml::Value,
        latlon: bool,
    ) -> Result<Vec<[f64; 2]>, ScenarioError> {
        let Some(mut ring) = pairs(raw) else {
            return Err(self.invalid(
                field.to_string(),
                raw.to_string(),
                if latlon {
                    "a list of vertices [[lat, lon], ...] in WGS-84 degrees".into()
                } else {
                    "a list of vertices [[x, y], ...] in km".into()
                },
            ));
        };
        if latlon {
            let frame = self.frame(field, &raw.to_string())?;
            for p in &mut ring {
                if !(-90.0..=90.0).contains(&p[0]) || !(-180.0..=180.0).contains(&p[1]) {
                    return Err(self.invalid(
                        field.to_string(),
                        format!("{p:?}"),
                        "[lat, lon] with the latitude in [-90, 90] and the longitude in [-180, 180] degrees".into(),
                    ));
                }
                *p = frame.to_local_km(p[0], p[1]);
            }
        }
        Ok(ring)
    }

    /// Holes as a list of rings.
    fn holes(
        &self,
        field: &str,
        raw: &toml::Value,
        latlon: bool,
    ) -> Result<Vec<Vec<[f64; 2]>>, ScenarioError> {
        let Some(list) = raw.as_array() else {
            return Err(self.invalid(
                field.to_string(),
                raw.to_string(),
                "a list of rings [[[x, y], ...], ...]".into(),
            ));
        };
        list.iter()
            .enumerate()
            .map(|(h, ring)| self.ring(&format!("{field}[{h}]"), ring, latlon))
            .collect()
    }

    /// One `[[obstacles]]` entry with a polygon or a zone file: its zones.
    fn entry(&self, k: usize, t: &toml::Table) -> Result<Vec<PolygonZone>, ScenarioError> {
        let sources: Vec<&str> = [KM, LATLON, GEOJSON, KML]
            .into_iter()
            .filter(|key| t.contains_key(*key))
            .collect();
        let [source] = sources.as_slice() else {
            return Err(self.invalid(
                format!("obstacles[{k}].{}", sources[1]),
                t[sources[1]].to_string(),
                format!(
                    "one of {KM}, {LATLON}, {GEOJSON} or {KML} per entry, not {} and {}",
                    sources[0], sources[1]
                ),
            ));
        };
        let field = format!("obstacles[{k}].{source}");
        let allowed: &[&str] = match *source {
            KM => &[KM, HOLES_KM, NAME],
            LATLON => &[LATLON, HOLES_LATLON, NAME],
            _ => &[*source],
        };
        if let Some(other) = t.keys().find(|key| !allowed.contains(&key.as_str())) {
            return Err(self.invalid(
                format!("obstacles[{k}].{other}"),
                t[other].to_string(),
                format!(
                    "an entry with {source} has only {} (x_km/y_km are for rectangles)",
                    allowed.join(", ")
                ),
            ));
        }
        if *source == GEOJSON || *source == KML {
            let raw = &t[*source];
            let Some(name) = raw.as_str() else {
                return Err(self.invalid(
                    field,
                    raw.to_string(),
                    format!(
                        "the path of a {} file, relative to the scenario",
                        if *source == KML { "KML" } else { "GeoJSON" }
                    ),
                ));
            };
            let frame = self.frame(&field, &raw.to_string())?;
            let path = self.base_dir.join(name);
            let read = if *source == KML {
                zone_files::read_kml(&path, &frame)
            } else {
                zone_files::read_geojson(&path, &frame)
            };
            return read.map_err(|issue| {
                let value = if issue.at.is_empty() {
                    raw.to_string()
                } else {
                    format!("{raw}, {}", issue.at)
                };
                self.invalid(field.clone(), value, issue.expected)
            });
        }
        let latlon = *source == LATLON;
        let polygon_km = self.ring(&field, &t[*source], latlon)?;
        let holes_key = if latlon { HOLES_LATLON } else { HOLES_KM };
        let holes_km = match t.get(holes_key) {
            Some(raw) => self.holes(&format!("obstacles[{k}].{holes_key}"), raw, latlon)?,
            None => Vec::new(),
        };
        let name = match t.get(NAME) {
            None => None,
            Some(toml::Value::String(n)) => Some(n.clone()),
            Some(other) => {
                return Err(self.invalid(
                    format!("obstacles[{k}].{NAME}"),
                    other.to_string(),
                    "a string".into(),
                ));
            }
        };
        let zone = PolygonZone {
            polygon_km,
            holes_km,
            name,
        };
        zone.check()
            .map_err(|expected| self.invalid(field, format!("{:?}", zone.polygon_km), expected))?;
        Ok(vec![zone])
    }

    /// `[region]` with a polygon: `polygon_km`, and `x_km` / `y_km` its bounding box.
    fn region(&self, region: &mut toml::Table) -> Result<(), ScenarioError> {
        let (has_km, has_latlon) = (region.contains_key(KM), region.contains_key(LATLON));
        if !has_km && !has_latlon {
            return Ok(());
        }
        let key = if has_km { KM } else { LATLON };
        let field = format!("region.{key}");
        if has_km && has_latlon {
            return Err(self.invalid(
                field,
                region[KM].to_string(),
                format!("either {KM} or {LATLON}, not both"),
            ));
        }
        if let Some(other) = region.keys().find(|k| k.as_str() != key) {
            return Err(self.invalid(
                format!("region.{other}"),
                region[other].to_string(),
                format!("a region given by {key} only (its bounding box is the x_km / y_km range)"),
            ));
        }
        let ring = self.ring(&field, &region[key], has_latlon)?;
        let zone = PolygonZone::new(ring.clone());
        zone.check()
            .map_err(|expected| self.invalid(field.clone(), format!("{ring:?}"), expected))?;
        let (x, y) = zone.bounding_box();
        region.remove(LATLON);
        region.insert(KM.into(), toml::Value::try_from(&ring).expect("numbers"));
        region.insert("x_km".into(), toml::Value::try_from(x).expect("numbers"));
        region.insert("y_km".into(), toml::Value::try_from(y).expect("numbers"));
        Ok(())
    }
}

/// Moves every `[[obstacles]]` entry with a polygon or a zone file to `polygons`, and a
/// region polygon to `region.polygon_km` with its bounding box, each checked with its place
/// in the file named. Zone files are read relative to `base_dir`.
pub(super) fn resolve(
    table: &mut toml::Table,
    source_name: &str,
    base_dir: &Path,
) -> Result<(), ScenarioError> {
    let r = Resolver {
        source_name,
        base_dir,
        geo: table.get("geo").and_then(|v| v.clone().try_into().ok()),
    };
    if let Some(toml::Value::Table(region)) = table.get_mut("region") {
        r.region(region)?;
    }
    let Some(toml::Value::Array(entries)) = table.remove("obstacles") else {
        return Ok(());
    };
    let mut rectangles = Vec::new();
    let mut polygons: Vec<toml::Value> = match table.remove("polygons") {
        Some(toml::Value::Array(a)) => a,
        _ => Vec::new(),
    };
    for (k, entry) in entries.into_iter().enumerate() {
        let zones = match entry.as_table() {
            Some(t)
                if [KM, LATLON, GEOJSON, KML]
                    .iter()
                    .any(|key| t.contains_key(*key)) =>
            {
                r.entry(k, t)?
            }
            _ => {
                rectangles.push(entry);
                continue;
            }
        };
        polygons.extend(
            zones
                .iter()
                .map(|z| toml::Value::try_from(z).expect("a zone is representable in TOML")),
        );
    }
    if !rectangles.is_empty() {
        table.insert("obstacles".into(), toml::Value::Array(rectangles));
    }
    if !polygons.is_empty() {
        table.insert("polygons".into(), toml::Value::Array(polygons));
    }
    Ok(())
}
