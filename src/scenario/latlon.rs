//! Points given in latitude and longitude instead of km.
//!
//! With a `[geo]` table, every *point* of a scenario may be written as `[lat, lon]` in WGS-84
//! degrees under the same name with `_latlon_deg` in place of `_km`:
//! `mission.start_latlon_deg`, `mission.target_latlon_deg`,
//! `mission.waypoints[i].position_latlon_deg` and `radars[i].position_latlon_deg`. Each is
//! converted to km in the `[geo]` frame ([`crate::geo::LocalFrame::to_local_km`]) before the
//! scenario is read, so everything downstream sees km. Rectangles (region, obstacles, risk
//! breakpoints) stay in km: the model's rectangles are axis-aligned in the local frame, and
//! a box in latitude and longitude is not such a rectangle.
//!
//! Rules, each an error naming the field: a point is given one way, not both; a
//! `_latlon_deg` field needs the `[geo]` table; it is `[lat, lon]`, two finite numbers with
//! the latitude in [−90, 90] and the longitude in [−180, 180]. A file without any
//! `_latlon_deg` field is read exactly as before (with line and column in error messages).

use super::{Geo, ScenarioError, validate};
use crate::geo::LocalFrame;

/// Where points may be given in degrees: (table path, field stem).
const POINTS: [(&str, &str); 2] = [("mission", "start"), ("mission", "target")];

/// The TOML table with every `_latlon_deg` point converted to km, or `None` when the text
/// has none (or is not TOML: the ordinary reader then reports it with its position).
pub(super) fn resolve(text: &str, source_name: &str) -> Result<Option<toml::Table>, ScenarioError> {
    let Ok(mut table) = text.parse::<toml::Table>() else {
        return Ok(None);
    };
    let mut sites: Vec<(String, Vec<PathStep>, String)> = Vec::new();
    for (parent, stem) in POINTS {
        if let Some(t) = table.get(parent).and_then(toml::Value::as_table)
            && t.contains_key(&format!("{stem}_latlon_deg"))
        {
            sites.push((
                format!("{parent}.{stem}"),
                vec![PathStep::Key(parent.into())],
                stem.into(),
            ));
        }
    }
    for (array_parent, array, stem) in [
        (Some("mission"), "waypoints", "position"),
        (None, "radars", "position"),
    ] {
        let list = match array_parent {
            Some(p) => table
                .get(p)
                .and_then(toml::Value::as_table)
                .and_then(|t| t.get(array)),
            None => table.get(array),
        };
        let Some(items) = list.and_then(toml::Value::as_array) else {
            continue;
        };
        for (i, item) in items.iter().enumerate() {
            if item
                .as_table()
                .is_some_and(|t| t.contains_key(&format!("{stem}_latlon_deg")))
            {
                let prefix = array_parent.map_or(String::new(), |p| format!("{p}."));
                let mut path: Vec<PathStep> = array_parent
                    .map(|p| PathStep::Key(p.into()))
                    .into_iter()
                    .collect();
                path.push(PathStep::Key(array.into()));
                path.push(PathStep::Index(i));
                sites.push((format!("{prefix}{array}[{i}].{stem}"), path, stem.into()));
            }
        }
    }
    if sites.is_empty() {
        return Ok(None);
    }
    let invalid = |field: String, value: String, expected: String| ScenarioError::Invalid {
        source_name: source_name.to_string(),
        field,
        value,
        expected,
    };
    let geo: Option<Geo> = match table.get("geo") {
        None => None,
        Some(v) => {
            Some(
                v.clone()
                    .try_into()
                    .map_err(|e: toml::de::Error| ScenarioError::Parse {
                        source_name: source_name.to_string(),
                        message: format!("[geo]: {}", e.message()),
                    })?,
            )
        }
    };
    for (name, path, stem) in sites {
        let field = format!("{name}_latlon_deg");
        let holder = walk(&mut table, &path).expect("the site was found above");
        let raw = holder
            .remove(&format!("{stem}_latlon_deg"))
            .expect("the site was found above");
        if holder.contains_key(&format!("{stem}_km")) {
            return Err(invalid(
                field,
                raw.to_string(),
                format!("either {name}_km or {name}_latlon_deg, not both"),
            ));
        }
        let Some(g) = &geo else {
            return Err(invalid(
                field,
                raw.to_string(),
                "a [geo] table (origin_lat_deg, origin_lon_deg, origin_alt_m) to place latitude and longitude in the local frame".into(),
            ));
        };
        validate::geo_origin(g).map_err(|i| invalid(i.field, i.value, i.expected))?;
        let numbers: Option<Vec<f64>> = raw.as_array().map(|a| {
            a.iter()
                .filter_map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                .collect()
        });
        let [lat, lon] = match numbers.as_deref() {
            Some(&[lat, lon]) if raw.as_array().is_some_and(|a| a.len() == 2) => [lat, lon],
            _ => {
                return Err(invalid(
                    field,
                    raw.to_string(),
                    "[lat, lon]: two numbers, WGS-84 degrees".into(),
                ));
            }
        };
        if !lat.is_finite() || !lon.is_finite() {
            return Err(invalid(
                field,
                format!("{:?}", [lat, lon]),
                "finite [lat, lon] in degrees".into(),
            ));
        }
        if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
            return Err(invalid(
                field,
                format!("{:?}", [lat, lon]),
                "[lat, lon] with the latitude in [-90, 90] and the longitude in [-180, 180] degrees".into(),
            ));
        }
        let km = LocalFrame::new(g).to_local_km(lat, lon);
        holder.insert(
            format!("{stem}_km"),
            toml::Value::Array(vec![km[0].into(), km[1].into()]),
        );
    }
    Ok(Some(table))
}

/// One step into the TOML tree.
enum PathStep {
    Key(String),
    Index(usize),
}

/// The table at `path` (tables and arrays of tables).
fn walk<'a>(table: &'a mut toml::Table, path: &[PathStep]) -> Option<&'a mut toml::Table> {
    let mut here = table;
    let mut steps = path.iter().peekable();
    while let Some(step) = steps.next() {
        let PathStep::Key(key) = step else {
            return None;
        };
        let value = here.get_mut(key)?;
        here = match steps.peek() {
            Some(PathStep::Index(i)) => {
                steps.next();
                value.as_array_mut()?.get_mut(*i)?.as_table_mut()?
            }
            _ => value.as_table_mut()?,
        };
    }
    Some(here)
}
