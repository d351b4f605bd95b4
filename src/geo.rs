//! The scenario's local frame on the Earth: east/north kilometres ↔ WGS-84 latitude and
//! longitude.
//!
//! ## The mapping
//!
//! A scenario point (x, y) km is the point (east, north, up) = (1000·x, 1000·y, 0) m of the
//! local tangent plane (ENU) that touches the WGS-84 ellipsoid at the `[geo]` origin, and its
//! latitude and longitude are those of that point (the foot of the ellipsoid normal through
//! it). The plane touches the ellipsoid itself, not a surface at `origin_alt_m`: a plane
//! raised by h would shrink every ground distance by h/R (7.7 cm per km at 488 m). The
//! inverse intersects the ellipsoid normal at (φ, λ) with the tangent plane, so
//! [`LocalFrame::to_local_km`] undoes [`LocalFrame::to_geodetic`] exactly, to rounding
//! (tested: below 1 µm out to 200 km). Altitudes are not taken from the plane (which rises
//! above the ellipsoid by d²/2R away from the origin): the model is flat, so a flight level
//! is the same height everywhere, `origin_alt_m + 1000 · height_km` above mean sea level
//! ([`LocalFrame::altitude_m`]).
//!
//! ## Accuracy over the region
//!
//! Near the origin the map is exact. Directions from the origin are kept (the geodesic from
//! the origin to a mapped point leaves at azimuth atan2(x, y) to within 1e-6 rad), and a
//! point d km from the origin in the plane lies a little less far on the ground, by
//! d³/(3R²) (R ≈ 6371 km): 8 µm at 1 km, 1.4 cm at 12 km (the paper's region), 8.2 m at
//! 100 km (so the local scale along a radius is about 1 − (d/R)², off by 2.5e-4 at 100 km).
//! The azimuths and the distances are tested against geodesics computed independently with
//! `geographiclib-rs` (Karney's algorithms). A scenario with `[geo]` must therefore keep everything it draws within
//! [`MAX_DISTANCE_KM`] of the origin; validation also rejects a map that contains a pole or
//! crosses the antimeridian (longitudes would wrap inside the files).
//!
//! Heights: `origin_alt_m` is above mean sea level, which is what QGroundControl's home
//! position, MAVLink's `MAV_FRAME_GLOBAL` and KML's `absolute` mode mean. RFC 7946 reads a
//! GeoJSON height as above the ellipsoid; the two differ by the geoid undulation (−106 m to
//! +85 m worldwide), which this crate does not model: give `origin_alt_m` as an ellipsoidal
//! height if the GeoJSON heights must be exact.
//!
//! ## Why `map_3d`
//!
//! The ENU ↔ ECEF ↔ geodetic conversions come from the `map_3d` crate: a port of the widely
//! used pymap3d, no dependencies, the exact closed forms for geodetic → ECEF → ENU and a
//! one-step-refined You (2000) solution for ECEF → geodetic, which is accurate to far below a
//! millimetre at flight altitudes (the round-trip test bounds it). `geographiclib-rs` has no
//! local-Cartesian projection, only geodesics, so it is used in the tests as the independent
//! reference.

use map_3d::Ellipsoid;
use serde::{Deserialize, Serialize};

/// Largest distance from the `[geo]` origin to any corner of the region, the obstacles, the
/// risk cells or a radar, km: there the tangent plane puts points 8.2 m too far out
/// (d³/3R²) and its radial scale is off by 2.5e-4.
pub const MAX_DISTANCE_KM: f64 = 100.0;

/// The scenario's `[geo]` table: the geodetic origin of the local frame: x points east and y north, in km, in the plane
/// tangent to the WGS-84 ellipsoid at this point (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geo {
    /// WGS-84 latitude of the point (0, 0) km, degrees north, in [−90, 90].
    pub origin_lat_deg: f64,
    /// WGS-84 longitude of the point (0, 0) km, degrees east, in [−180, 180].
    pub origin_lon_deg: f64,
    /// Altitude of the scenario's ground level (0 km elevation) above mean sea level, m.
    /// Flight altitudes are `origin_alt_m + 1000 · vehicle.altitude_km`.
    pub origin_alt_m: f64,
}

/// A WGS-84 position: latitude and longitude in degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatLon {
    /// Degrees north.
    pub lat_deg: f64,
    /// Degrees east, in [−180, 180].
    pub lon_deg: f64,
}

/// The tangent plane at a `[geo]` origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    origin: Geo,
    lat0: f64,
    lon0: f64,
}

impl LocalFrame {
    /// The frame at an origin (validated: latitude and longitude in range, all finite).
    pub fn new(origin: &Geo) -> LocalFrame {
        LocalFrame {
            origin: *origin,
            lat0: origin.origin_lat_deg.to_radians(),
            lon0: origin.origin_lon_deg.to_radians(),
        }
    }

    /// The frame of a scenario's `[geo]` table (`scenario.geo`), or an error naming the
    /// missing table for `format`.
    pub fn of(geo: Option<&Geo>, format: &str) -> Result<LocalFrame, crate::Error> {
        geo.map(LocalFrame::new)
            .ok_or_else(|| crate::Error::Export {
                format: format.to_string(),
                message: MISSING_GEO.to_string(),
            })
    }

    /// The origin this frame was built from.
    pub fn origin(&self) -> &Geo {
        &self.origin
    }

    /// Latitude and longitude of the scenario point (x, y) km.
    pub fn to_geodetic(&self, p_km: [f64; 2]) -> LatLon {
        let (lat, lon, _) = map_3d::enu2geodetic(
            1000.0 * p_km[0],
            1000.0 * p_km[1],
            0.0,
            self.lat0,
            self.lon0,
            0.0,
            Ellipsoid::WGS84,
        );
        LatLon {
            lat_deg: lat.to_degrees(),
            lon_deg: lon.to_degrees(),
        }
    }

    /// The scenario point (x, y) km whose latitude and longitude are these: where the
    /// ellipsoid normal at (φ, λ) meets the tangent plane.
    pub fn to_local_km(&self, lat_deg: f64, lon_deg: f64) -> [f64; 2] {
        let (lat, lon) = (lat_deg.to_radians(), lon_deg.to_radians());
        let enu =
            |h: f64| map_3d::geodetic2enu(lat, lon, h, self.lat0, self.lon0, 0.0, Ellipsoid::WGS84);
        // ECEF is affine in the height along the normal, so is ENU: solve up = 0 exactly.
        let (e0, n0, u0) = enu(0.0);
        let (e1, n1, u1) = enu(1000.0);
        let s = -u0 / (u1 - u0);
        [(e0 + s * (e1 - e0)) / 1000.0, (n0 + s * (n1 - n0)) / 1000.0]
    }

    /// Height above mean sea level, m, of a point `height_km` above the scenario's ground
    /// level (0 km elevation).
    pub fn altitude_m(&self, height_km: f64) -> f64 {
        self.origin.origin_alt_m + 1000.0 * height_km
    }

    /// The point where the Earth's axis meets the tangent plane, km, if it does (not at the
    /// equator): the image of both poles, and the centre round which longitude turns in the
    /// plane (every meridian plane contains the axis).
    pub fn pole_km(&self) -> Option<[f64; 2]> {
        if self.lat0.abs() < 1e-9 {
            return None;
        }
        let pole_deg = 90.0_f64.copysign(self.lat0);
        Some(self.to_local_km(pole_deg, 0.0))
    }
}

impl LocalFrame {
    /// The closed, counter-clockwise ring of the rectangle x ∈ `x_km`, y ∈ `y_km` in
    /// latitude and longitude: corners from (x_min, y_min) east, then north, west and south
    /// back to the first, each side cut into pieces of at most [`RING_SEGMENT_KM`] so that
    /// straight lines in longitude and latitude follow the plane's straight sides to within
    /// a centimetre (a side's image is curved: a 1 km piece bows by L²·tan|φ|/8R ≈ 2 cm at
    /// 45°, a 0.5 km piece by 5 mm).
    pub fn ring(&self, x_km: [f64; 2], y_km: [f64; 2]) -> Vec<LatLon> {
        self.ring_with(x_km, y_km, RING_SEGMENT_KM)
    }

    /// [`LocalFrame::ring`] with pieces of at most `max_piece_km`.
    pub fn ring_with(&self, x_km: [f64; 2], y_km: [f64; 2], max_piece_km: f64) -> Vec<LatLon> {
        let corners = [
            [x_km[0], y_km[0]],
            [x_km[1], y_km[0]],
            [x_km[1], y_km[1]],
            [x_km[0], y_km[1]],
        ];
        self.polygon_ring_with(&corners, max_piece_km)
    }

    /// The closed ring of a polygon given by its corners in km (not repeated), each side cut
    /// into pieces of at most `max_piece_km` so that the ring follows the local frame's
    /// straight sides on a map.
    pub fn polygon_ring_with(&self, corners: &[[f64; 2]], max_piece_km: f64) -> Vec<LatLon> {
        let n = corners.len();
        let mut ring = Vec::new();
        for k in 0..n {
            let (a, b) = (corners[k], corners[(k + 1) % n]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            let pieces = (len / max_piece_km).ceil().max(1.0) as usize;
            for i in 0..pieces {
                let s = i as f64 / pieces as f64;
                ring.push(self.to_geodetic([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]));
            }
        }
        ring.push(ring[0]);
        ring
    }
}

/// Longest piece of a rectangle's side in [`LocalFrame::ring`], km.
pub const RING_SEGMENT_KM: f64 = 0.5;

/// The message of an export that needs `[geo]` on a scenario without it.
pub const MISSING_GEO: &str = "the scenario has no [geo] table: add one with origin_lat_deg, \
     origin_lon_deg and origin_alt_m (the WGS-84 position of the point (0, 0) km and the \
     altitude of the ground level above mean sea level) to place the plan on the Earth";

/// Longitude difference a − b wrapped into (−180, 180], degrees.
pub fn wrap_lon_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    if d > 180.0 { d - 360.0 } else { d }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(lat: f64, lon: f64) -> LocalFrame {
        LocalFrame::new(&Geo {
            origin_lat_deg: lat,
            origin_lon_deg: lon,
            origin_alt_m: 120.0,
        })
    }

    #[test]
    fn origin_maps_to_itself() {
        let f = frame(47.397742, 8.545594);
        let p = f.to_geodetic([0.0, 0.0]);
        assert!((p.lat_deg - 47.397742).abs() < 1e-12);
        assert!((p.lon_deg - 8.545594).abs() < 1e-12);
    }

    #[test]
    fn one_km_east_at_the_equator_is_one_over_a_radians() {
        // At (0, 0) the plane point (1 km, 0, 0) lies on the ray to longitude atan(1/a).
        let f = LocalFrame::new(&Geo {
            origin_lat_deg: 0.0,
            origin_lon_deg: 0.0,
            origin_alt_m: 0.0,
        });
        let p = f.to_geodetic([1.0, 0.0]);
        let expected = (1.0_f64 / 6378.137).atan().to_degrees();
        assert!((p.lon_deg - expected).abs() < 1e-12, "{p:?}");
        assert!(p.lat_deg.abs() < 1e-12);
    }

    #[test]
    fn round_trip_from_metres_to_200_km() {
        for &(lat, lon) in &[(47.4, 8.5), (-35.36, 149.16), (0.0, 0.0), (78.2, 15.6)] {
            let f = frame(lat, lon);
            for &d in &[0.001, 1.0, 12.0, 100.0, 200.0] {
                for k in 0..8 {
                    let th = f64::from(k) * std::f64::consts::FRAC_PI_4 + 0.3;
                    let p = [d * th.cos(), d * th.sin()];
                    let g = f.to_geodetic(p);
                    let back = f.to_local_km(g.lat_deg, g.lon_deg);
                    let err_m = 1000.0 * (back[0] - p[0]).hypot(back[1] - p[1]);
                    assert!(err_m < 1e-6, "origin ({lat}, {lon}), {p:?}: {err_m} m");
                }
            }
        }
    }

    #[test]
    fn north_is_north_and_east_is_east() {
        let f = frame(-35.36, 149.16);
        let n = f.to_geodetic([0.0, 5.0]);
        let e = f.to_geodetic([5.0, 0.0]);
        assert!(n.lat_deg > -35.36 && (n.lon_deg - 149.16).abs() < 1e-9);
        // The tangent line of the parallel leaves it towards the equator, by e²·tan|φ|/2R.
        assert!(e.lon_deg > 149.16 && (e.lat_deg + 35.36).abs() < 1e-4);
    }

    #[test]
    fn wrap_lon_stays_in_half_open_range() {
        assert!((wrap_lon_deg(179.0, -179.0) - (-2.0)).abs() < 1e-12);
        assert!((wrap_lon_deg(-179.0, 179.0) - 2.0).abs() < 1e-12);
        assert!((wrap_lon_deg(10.0, 10.0)).abs() < 1e-12);
        assert!((wrap_lon_deg(0.0, 180.0) - 180.0).abs() < 1e-12);
    }

    #[test]
    fn pole_lies_north_of_a_northern_origin() {
        let f = frame(89.0, 0.0);
        let p = f.pole_km().unwrap();
        // About 111 km north along the meridian.
        assert!(p[0].abs() < 1e-6 && (p[1] - 111.7).abs() < 1.0, "{p:?}");
        assert!(frame(0.0, 10.0).pole_km().is_none());
    }
}
