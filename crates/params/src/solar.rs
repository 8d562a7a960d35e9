//! Where the sun stands for a place and a moment: the NOAA general solar-position
//! formulas (Spencer 1971 Fourier series for the declination and the equation of time).
//!
//! Source: NOAA Global Monitoring Division, "General Solar Position Calculations"
//! (gml.noaa.gov/grad/solcalc/solareqns.PDF), after J. W. Spencer, "Fourier series
//! representation of the position of the sun", Search 2(5), 1971. Accuracy is about
//! 0.1–0.2° in elevation, ample for lighting; atmospheric refraction is not added (it
//! lifts the apparent sun by about 0.5° at the horizon and < 0.03° above 30°).
//!
//! Promise: [`parse_time`] reads `YYYY-MM-DDTHH:MM[:SS][.f](Z|±HH:MM)` (a space may stand
//! for `T`) and refuses times without a UTC offset; [`solar_position`] gives azimuth
//! (degrees clockwise from north, docs/design.md section 2) and elevation above the horizon.

use std::f64::consts::PI;

/// A civil date and time with its offset from UTC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZonedTime {
    /// Year (proleptic Gregorian).
    pub year: i32,
    /// Month 1..=12.
    pub month: u32,
    /// Day of month 1..=31.
    pub day: u32,
    /// Hour 0..=23.
    pub hour: u32,
    /// Minute 0..=59.
    pub minute: u32,
    /// Seconds 0..61 (fractions allowed).
    pub second: f64,
    /// Local time minus UTC, minutes (+09:00 is 540).
    pub offset_minutes: i32,
}

impl ZonedTime {
    /// The same clock `seconds` later (or earlier, when negative), in the same UTC offset.
    pub fn plus_seconds(&self, seconds: f64) -> ZonedTime {
        let local = days_from_civil(self.year, self.month, self.day) as f64 * 86400.0
            + self.hour as f64 * 3600.0
            + self.minute as f64 * 60.0
            + self.second
            + seconds;
        let day = (local / 86400.0).floor();
        let rest = local - day * 86400.0;
        let (year, month, d) = civil_from_days(day as i64);
        let hour = ((rest / 3600.0).floor() as u32).min(23);
        let minute = (((rest - hour as f64 * 3600.0) / 60.0).floor() as u32).min(59);
        let second = (rest - hour as f64 * 3600.0 - minute as f64 * 60.0).max(0.0);
        ZonedTime {
            year,
            month,
            day: d,
            hour,
            minute,
            second,
            offset_minutes: self.offset_minutes,
        }
    }
}

/// Sun position and the intermediate quantities of the formulas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolarPosition {
    /// Degrees clockwise from north (0 = north, 90 = east, 180 = south).
    pub azimuth_deg: f64,
    /// Degrees above the horizon (negative: below).
    pub elevation_deg: f64,
    /// Solar declination δ, degrees.
    pub declination_deg: f64,
    /// Equation of time, minutes (apparent minus mean solar time).
    pub equation_of_time_min: f64,
    /// Hour angle, degrees (0 at solar noon, negative in the morning).
    pub hour_angle_deg: f64,
}

/// Parses `2026-02-01T10:00+09:00` and its variants (seconds, fractions, `Z`, a space).
pub fn parse_time(s: &str) -> Result<ZonedTime, String> {
    let fail = |why: &str| {
        Err(format!(
            "{why}; expected a local date and time with its UTC offset, e.g. \"2026-02-01T10:00+09:00\", found \"{s}\""
        ))
    };
    let t = s.trim();
    if t.len() < 16 || !t.is_ascii() {
        return fail("not a date and time");
    }
    let (date, rest) = t.split_at(10);
    let rest = match rest.strip_prefix(['T', 't', ' ']) {
        Some(r) => r,
        None => return fail("the date must be followed by T and the time"),
    };
    let num = |x: &str| x.parse::<u32>().ok();
    let d: Vec<&str> = date.split('-').collect();
    let (year, month, day) = match d.as_slice() {
        [y, m, dd] if y.len() == 4 && m.len() == 2 && dd.len() == 2 => {
            match (y.parse::<i32>().ok(), num(m), num(dd)) {
                (Some(y), Some(m), Some(dd)) => (y, m, dd),
                _ => return fail("the date is not YYYY-MM-DD"),
            }
        }
        _ => return fail("the date is not YYYY-MM-DD"),
    };
    if !(1..=12).contains(&month) || day < 1 || day > days_in_month(year, month) {
        return fail("no such day");
    }
    // Split the clock from the offset.
    let (clock, offset_minutes) = if let Some(c) = rest.strip_suffix(['Z', 'z']) {
        (c, 0)
    } else if let Some(i) = rest.rfind(['+', '-']) {
        let (c, o) = rest.split_at(i);
        let sign = if o.starts_with('-') { -1 } else { 1 };
        let parts: Vec<&str> = o[1..].split(':').collect();
        match parts.as_slice() {
            [h, m] if h.len() == 2 && m.len() == 2 => match (num(h), num(m)) {
                (Some(h), Some(m)) if h <= 14 && m < 60 => (c, sign * (h * 60 + m) as i32),
                _ => return fail("the UTC offset is not ±HH:MM"),
            },
            _ => return fail("the UTC offset is not ±HH:MM"),
        }
    } else {
        return fail("the time has no UTC offset (add Z or ±HH:MM)");
    };
    let c: Vec<&str> = clock.split(':').collect();
    let (hour, minute, second) = match c.as_slice() {
        [h, m] if h.len() == 2 && m.len() == 2 => (num(h), num(m), Some(0.0)),
        [h, m, sec] if h.len() == 2 && m.len() == 2 && sec.len() >= 2 => (
            num(h),
            num(m),
            sec.parse::<f64>().ok().filter(|x| x.is_finite()),
        ),
        _ => return fail("the time is not HH:MM or HH:MM:SS"),
    };
    match (hour, minute, second) {
        (Some(h), Some(m), Some(sec)) if h < 24 && m < 60 && (0.0..61.0).contains(&sec) => {
            Ok(ZonedTime {
                year,
                month,
                day,
                hour: h,
                minute: m,
                second: sec,
                offset_minutes,
            })
        }
        _ => fail("the time is out of range"),
    }
}

fn is_leap(y: i32) -> bool {
    (y % 4 == 0 && y % 100 != 0) || y % 400 == 0
}

fn days_in_month(y: i32, m: u32) -> u32 {
    match m {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        2 if is_leap(y) => 29,
        _ => 28,
    }
}

/// Days since 1970-01-01 of a civil date (H. Hinnant's `days_from_civil`).
fn days_from_civil(y: i32, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y as i64 - 1 } else { y as i64 };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m as i64 + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d as i64 - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146097 + doe - 719468
}

/// Civil date of a day count since 1970-01-01 (inverse of [`days_from_civil`]).
fn civil_from_days(z: i64) -> (i32, u32, u32) {
    let z = z + 719468;
    let era = z.div_euclid(146097);
    let doe = z - era * 146097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = (yoe + era * 400 + if m <= 2 { 1 } else { 0 }) as i32;
    (y, m, d)
}

/// Sun position seen from `latitude_deg` (north positive), `longitude_deg` (east
/// positive) at time `t`.
pub fn solar_position(latitude_deg: f64, longitude_deg: f64, t: &ZonedTime) -> SolarPosition {
    // The moment in UTC: days since the epoch and minutes into the UTC day.
    let local_min = t.hour as f64 * 60.0 + t.minute as f64 + t.second / 60.0;
    let utc_total = days_from_civil(t.year, t.month, t.day) as f64 * 1440.0 + local_min
        - t.offset_minutes as f64;
    let utc_day = (utc_total / 1440.0).floor();
    let utc_min = utc_total - utc_day * 1440.0;
    let (y, _, _) = civil_from_days(utc_day as i64);
    let day_of_year = utc_day - days_from_civil(y, 1, 1) as f64 + 1.0;
    let year_days = if is_leap(y) { 366.0 } else { 365.0 };

    // Fractional year γ, radians.
    let g = 2.0 * PI / year_days * (day_of_year - 1.0 + (utc_min / 60.0 - 12.0) / 24.0);
    // Equation of time (minutes) and declination (radians), Spencer's series.
    let eqtime = 229.18
        * (0.000075 + 0.001868 * g.cos()
            - 0.032077 * g.sin()
            - 0.014615 * (2.0 * g).cos()
            - 0.040849 * (2.0 * g).sin());
    let decl = 0.006918 - 0.399912 * g.cos() + 0.070257 * g.sin() - 0.006758 * (2.0 * g).cos()
        + 0.000907 * (2.0 * g).sin()
        - 0.002697 * (3.0 * g).cos()
        + 0.00148 * (3.0 * g).sin();

    // True solar time (minutes) and hour angle (degrees); longitude east positive.
    let true_solar = utc_min + eqtime + 4.0 * longitude_deg;
    let ha_deg = (true_solar / 4.0 - 180.0 + 540.0).rem_euclid(360.0) - 180.0;
    let (lat, ha) = (latitude_deg.to_radians(), ha_deg.to_radians());

    // Zenith angle φ: cos φ = sin lat sin δ + cos lat cos δ cos h.
    let cos_zen = (lat.sin() * decl.sin() + lat.cos() * decl.cos() * ha.cos()).clamp(-1.0, 1.0);
    let elevation = 90.0 - cos_zen.acos().to_degrees();
    // Azimuth from south, westward positive, turned to clockwise-from-north.
    let az_south = ha
        .sin()
        .atan2(ha.cos() * lat.sin() - decl.tan() * lat.cos());
    let azimuth = (az_south.to_degrees() + 180.0).rem_euclid(360.0);

    SolarPosition {
        azimuth_deg: azimuth,
        elevation_deg: elevation,
        declination_deg: decl.to_degrees(),
        equation_of_time_min: eqtime,
        hour_angle_deg: ha_deg,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(s: &str) -> ZonedTime {
        parse_time(s).unwrap()
    }

    #[test]
    fn parses_the_documented_forms() {
        let t = at("2026-02-01T10:00+09:00");
        assert_eq!(
            (t.year, t.month, t.day, t.hour, t.minute, t.offset_minutes),
            (2026, 2, 1, 10, 0, 540)
        );
        assert_eq!(at("2026-02-01 10:00:30.5Z").second, 30.5);
        assert_eq!(at("2026-07-01T08:15:00-05:30").offset_minutes, -330);
        for bad in [
            "2026-02-01T10:00",
            "2026-02-30T10:00Z",
            "2026-13-01T10:00Z",
            "noon",
            "2026-02-01T25:00Z",
            "2026-02-01T10:00+9",
        ] {
            assert!(parse_time(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn civil_day_counts_round_trip() {
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11017);
        for z in [-1000, 0, 11016, 20000, 30000] {
            let (y, m, d) = civil_from_days(z);
            assert_eq!(days_from_civil(y, m, d), z);
        }
    }

    #[test]
    fn declination_at_solstices_and_equinox() {
        // Tropic latitude 23.44° at the solstices, ~0 at the March equinox.
        let jun = solar_position(0.0, 0.0, &at("2026-06-21T12:00Z"));
        let dec = solar_position(0.0, 0.0, &at("2026-12-21T12:00Z"));
        let mar = solar_position(0.0, 0.0, &at("2026-03-20T12:00Z"));
        assert!(
            (jun.declination_deg - 23.44).abs() < 0.15,
            "{}",
            jun.declination_deg
        );
        assert!(
            (dec.declination_deg + 23.44).abs() < 0.15,
            "{}",
            dec.declination_deg
        );
        assert!(mar.declination_deg.abs() < 0.5, "{}", mar.declination_deg);
    }

    #[test]
    fn equation_of_time_extremes() {
        // About −14.2 min around 11 February and +16.4 min around 3 November.
        let feb = solar_position(0.0, 0.0, &at("2026-02-11T12:00Z"));
        let nov = solar_position(0.0, 0.0, &at("2026-11-03T12:00Z"));
        assert!(
            (feb.equation_of_time_min + 14.2).abs() < 0.4,
            "{}",
            feb.equation_of_time_min
        );
        assert!(
            (nov.equation_of_time_min - 16.4).abs() < 0.4,
            "{}",
            nov.equation_of_time_min
        );
    }

    #[test]
    fn solar_noon_elevation_is_90_minus_latitude_plus_declination() {
        // Morioka (39.7 N, 141.1 E), 1 February 2026, JST: scan the day for the highest sun.
        let (lat, lon) = (39.7, 141.1);
        let mut best = (f64::MIN, 0u32, 0.0);
        for minute in 8 * 60..16 * 60 {
            let t = ZonedTime {
                year: 2026,
                month: 2,
                day: 1,
                hour: minute / 60,
                minute: minute % 60,
                second: 0.0,
                offset_minutes: 540,
            };
            let p = solar_position(lat, lon, &t);
            if p.elevation_deg > best.0 {
                best = (p.elevation_deg, minute, p.azimuth_deg);
            }
        }
        let noon = ZonedTime {
            year: 2026,
            month: 2,
            day: 1,
            hour: best.1 / 60,
            minute: best.1 % 60,
            second: 0.0,
            offset_minutes: 540,
        };
        let p = solar_position(lat, lon, &noon);
        assert!(
            (best.0 - (90.0 - lat + p.declination_deg)).abs() < 0.02,
            "{best:?} decl {}",
            p.declination_deg
        );
        // Solar noon there: 12:00 − 4 min/° × (141.1° − 135°) − EoT (−13.5 min) ≈ 11:49.
        assert!(
            (11 * 60 + 46..=11 * 60 + 52).contains(&best.1),
            "noon at minute {}",
            best.1
        );
        assert!((best.2 - 180.0).abs() < 0.5, "azimuth at noon {}", best.2);
        // February sun at 39.7 N peaks near 33°.
        assert!((best.0 - 33.1).abs() < 0.5);
    }

    #[test]
    fn morning_sun_is_in_the_east_and_evening_in_the_west() {
        let am = solar_position(39.7, 141.1, &at("2026-02-01T08:00+09:00"));
        let pm = solar_position(39.7, 141.1, &at("2026-02-01T16:00+09:00"));
        assert!(
            am.azimuth_deg > 90.0 && am.azimuth_deg < 180.0,
            "{}",
            am.azimuth_deg
        );
        assert!(
            pm.azimuth_deg > 180.0 && pm.azimuth_deg < 270.0,
            "{}",
            pm.azimuth_deg
        );
        assert!(am.elevation_deg > 0.0 && pm.elevation_deg > 0.0);
        let night = solar_position(39.7, 141.1, &at("2026-02-01T23:00+09:00"));
        assert!(night.elevation_deg < -30.0);
    }

    #[test]
    fn same_moment_in_two_offsets_gives_the_same_sun() {
        let a = solar_position(47.0, 8.0, &at("2026-02-01T10:00+01:00"));
        let b = solar_position(47.0, 8.0, &at("2026-02-01T09:00Z"));
        assert!(
            (a.azimuth_deg - b.azimuth_deg).abs() < 1e-9
                && (a.elevation_deg - b.elevation_deg).abs() < 1e-9
        );
    }

    #[test]
    fn plus_seconds_crosses_days_and_years() {
        let t = parse_time("2026-12-31T23:30+09:00").unwrap();
        let u = t.plus_seconds(3600.0);
        assert_eq!(
            (u.year, u.month, u.day, u.hour, u.minute),
            (2027, 1, 1, 0, 30)
        );
        let v = u.plus_seconds(-3600.0 * 24.0);
        assert_eq!(
            (v.year, v.month, v.day, v.hour, v.minute),
            (2026, 12, 31, 0, 30)
        );
        assert_eq!(v.offset_minutes, 540);
    }
}
