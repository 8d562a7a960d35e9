//! Cloud temperature → crystal habit, aggregation, flake size, fall speed and wind coupling.
//!
//! The first virtual temperature of the thesis, the one *inside the snow cloud*, decides what
//! falls. The rules (our reconstruction; the thesis's own rules are not public):
//!
//! 1. **Habit** from the Nakaya / Magono–Lee temperature diagram (Magono & Lee 1966,
//!    J. Fac. Sci. Hokkaido Univ. Ser. VII 2(4); summarised by Libbrecht 2005, Rep. Prog.
//!    Phys. 68, fig. 2): plates 0 … −4 °C, needles −4 … −6, columns (sheaths) −6 … −10,
//!    sector plates −10 … −12, dendrites −12 … −16, plates −16 … −22, columns below −22.
//! 2. **Crystal size** per habit (typical maximum dimensions of single crystals, Libbrecht
//!    2005; Pruppacher & Klett 1997 ch. 2): plates 1 mm, needles 1.5 mm, columns 0.5 mm,
//!    sector plates 1.5 mm, dendrites 3 mm, cold plates 1 mm, cold columns 0.3 mm.
//! 3. **Aggregation** A(T) = 15 exp(T / 2 °C) (+1 for dendrites, which interlock): aggregates
//!    grow sharply towards 0 °C, where wet, sticky crystals form the large ぼたん雪 flakes of
//!    1–2 cm (Hobbs, Chang & Locatelli 1974, J. Geophys. Res. 79; aggregation maxima near
//!    0 °C and in the dendritic zone). Flake diameter D = D_crystal (1 + A).
//! 4. **Terminal speed**: single crystals (A → 0) fall at 0.3–0.6 m/s by habit; aggregates
//!    follow Locatelli & Hobbs 1974 (J. Geophys. Res. 79, 2185), unrimed, D in mm:
//!    dendrite aggregates v = 0.8 D^0.16, plate/column aggregates v = 0.69 D^0.41 (m/s). The
//!    two blend with weight min(A, 1).
//! 5. **Wind coupling**: with linear drag the flake relaxes to the air velocity with time
//!    constant τ = v_T / g (literature.md §1.3); the drift of a flake in a mean wind U is
//!    U / v_T metres sideways per metre of fall, so fine slow crystals are carried far and
//!    heavy ぼたん雪 falls steeply.
//! 6. **Flutter**: an Ornstein–Uhlenbeck random acceleration of RMS σ = f_r g and correlation
//!    time 0.3 s, so the flutter speed is about f_r v_T; f_r is 0.15 for plates and dendrites
//!    (they tumble and glide), 0.06 for needles and columns, 0.10 for aggregates.
//!
//! [`FlakeType::from_cloud`] gives the cloud's typical flake; [`FlakeType::sized`] the same
//! kind of flake at another diameter (the snowfall animation's spread of sizes), by the same
//! rules 4–6 through one code path, so the two never disagree.

use serde::Serialize;

/// Standard gravity, m/s².
pub const G: f32 = 9.81;

/// Crystal habit of the Nakaya / Magono–Lee diagram.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Habit {
    /// Thin hexagonal plates (0 … −4 °C).
    Plate,
    /// Needles (−4 … −6 °C).
    Needle,
    /// Hollow columns and sheaths (−6 … −10 °C).
    Column,
    /// Sector plates (−10 … −12 °C).
    SectorPlate,
    /// Stellar dendrites (−12 … −16 °C).
    Dendrite,
    /// Plates of the cold zone (−16 … −22 °C).
    ColdPlate,
    /// Columns and polycrystals of the cold zone (below −22 °C).
    ColdColumn,
}

impl Habit {
    /// The habit that grows at cloud temperature `t_cloud` (°C).
    pub fn at(t_cloud: f32) -> Habit {
        match t_cloud {
            t if t > -4.0 => Habit::Plate,
            t if t > -6.0 => Habit::Needle,
            t if t > -10.0 => Habit::Column,
            t if t > -12.0 => Habit::SectorPlate,
            t if t > -16.0 => Habit::Dendrite,
            t if t > -22.0 => Habit::ColdPlate,
            _ => Habit::ColdColumn,
        }
    }

    /// Typical maximum dimension of a single crystal, metres.
    pub fn crystal_diameter(self) -> f32 {
        1e-3 * match self {
            Habit::Plate => 1.0,
            Habit::Needle => 1.5,
            Habit::Column => 0.5,
            Habit::SectorPlate => 1.5,
            Habit::Dendrite => 3.0,
            Habit::ColdPlate => 1.0,
            Habit::ColdColumn => 0.3,
        }
    }

    /// Fall speed of a single (not aggregated) crystal, m/s.
    pub fn crystal_speed(self) -> f32 {
        match self {
            Habit::Plate | Habit::ColdPlate => 0.35,
            Habit::Needle => 0.6,
            Habit::Column => 0.55,
            Habit::SectorPlate => 0.4,
            Habit::Dendrite => 0.3,
            Habit::ColdColumn => 0.5,
        }
    }

    /// True for the branched habits whose aggregates follow the dendrite fall-speed law.
    pub fn is_dendritic(self) -> bool {
        matches!(self, Habit::Dendrite | Habit::SectorPlate)
    }

    /// Flutter ratio f_r: RMS flutter speed over terminal speed, for a single crystal.
    pub fn flutter_ratio(self) -> f32 {
        match self {
            Habit::Plate | Habit::SectorPlate | Habit::Dendrite | Habit::ColdPlate => 0.15,
            Habit::Needle | Habit::Column | Habit::ColdColumn => 0.06,
        }
    }
}

/// What falls from a cloud at one temperature: the flake type.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FlakeType {
    /// Crystal habit.
    pub habit: Habit,
    /// Aggregation number A (0 = single crystals).
    pub aggregation: f32,
    /// Flake diameter D, metres.
    pub diameter_m: f32,
    /// Terminal fall speed v_T in still air, m/s.
    pub terminal_speed: f32,
    /// Drag relaxation time τ = v_T / g, seconds (how fast the flake follows the wind).
    pub tau: f32,
    /// Sideways drift per metre of fall per m/s of wind, 1 / v_T (s/m).
    pub drift_per_wind: f32,
    /// RMS of the random (flutter) acceleration, m/s².
    pub flutter_sigma: f32,
    /// Correlation time of the flutter, seconds.
    pub flutter_tau: f32,
}

impl FlakeType {
    /// The flake type of a cloud at `t_cloud` °C, flutter scaled by `flutter` (1 = nominal).
    pub fn from_cloud(t_cloud: f32, flutter: f32) -> FlakeType {
        let habit = Habit::at(t_cloud);
        // Aggregation grows towards 0 °C; dendrites interlock (rule 3).
        let t = t_cloud.min(0.0);
        let aggregation = 15.0 * (t / 2.0).exp() + if habit == Habit::Dendrite { 1.0 } else { 0.0 };
        let diameter_m = habit.crystal_diameter() * (1.0 + aggregation);
        Self::of_aggregate(habit, aggregation, diameter_m, flutter)
    }

    /// The same kind of flake (habit, flutter scale) at diameter `diameter_m`: aggregation
    /// A = max(D / D_crystal − 1, 0) (rule 3 read backwards), then fall speed, τ, drift and
    /// flutter by the same laws as [`FlakeType::from_cloud`] (rules 4–6). A flake smaller
    /// than one crystal is a single crystal of that size, falling at the crystal speed.
    pub fn sized(&self, diameter_m: f32) -> FlakeType {
        let aggregation = (diameter_m / self.habit.crystal_diameter() - 1.0).max(0.0);
        // The flutter scale this type was made with: σ = scale · f_r(A) · g (rule 6).
        let scale = self.flutter_sigma / (flutter_ratio(self.habit, self.aggregation) * G);
        Self::of_aggregate(self.habit, aggregation, diameter_m, scale)
    }

    /// Rules 4–6 for a flake of `habit`, aggregation `aggregation` and diameter
    /// `diameter_m`, flutter scaled by `flutter`: the one code path of
    /// [`FlakeType::from_cloud`] and [`FlakeType::sized`].
    fn of_aggregate(habit: Habit, aggregation: f32, diameter_m: f32, flutter: f32) -> FlakeType {
        // Locatelli & Hobbs 1974 aggregates, blended with the single-crystal speed (rule 4).
        let d_mm = diameter_m * 1e3;
        let v_agg = if habit.is_dendritic() {
            0.8 * d_mm.powf(0.16)
        } else {
            0.69 * d_mm.powf(0.41)
        };
        let w = aggregation.min(1.0);
        let terminal_speed = (1.0 - w) * habit.crystal_speed() + w * v_agg;
        FlakeType {
            habit,
            aggregation,
            diameter_m,
            terminal_speed,
            tau: terminal_speed / G,
            drift_per_wind: 1.0 / terminal_speed,
            flutter_sigma: flutter * flutter_ratio(habit, aggregation) * G,
            flutter_tau: 0.3,
        }
    }
}

/// Flutter ratio of a flake of `habit` and aggregation A: the crystal's, blended towards
/// 0.10 for aggregates with weight min(A, 1) (rule 6).
fn flutter_ratio(habit: Habit, aggregation: f32) -> f32 {
    let w = aggregation.min(1.0);
    (1.0 - w) * habit.flutter_ratio() + w * 0.10
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn habit_follows_the_diagram_at_its_reference_temperatures() {
        let reference = [
            (-2.0, Habit::Plate),
            (-5.0, Habit::Needle),
            (-8.0, Habit::Column),
            (-11.0, Habit::SectorPlate),
            (-14.0, Habit::Dendrite),
            (-19.0, Habit::ColdPlate),
            (-30.0, Habit::ColdColumn),
        ];
        for (t, h) in reference {
            assert_eq!(Habit::at(t), h, "at {t} °C");
        }
    }

    #[test]
    fn botan_yuki_near_zero_fine_crystals_when_cold() {
        let warm = FlakeType::from_cloud(-0.5, 1.0);
        let cold = FlakeType::from_cloud(-20.0, 1.0);
        assert!(
            warm.diameter_m > 0.01,
            "ぼたん雪 should be over 1 cm: {}",
            warm.diameter_m
        );
        assert!(cold.diameter_m < 0.0015, "{}", cold.diameter_m);
        assert!(
            warm.terminal_speed > 1.0 && warm.terminal_speed < 2.5,
            "{}",
            warm.terminal_speed
        );
        assert!(cold.terminal_speed < 0.6);
        // Slow fine crystals drift further in the same wind.
        assert!(cold.drift_per_wind > 2.0 * warm.drift_per_wind);
        // Locatelli & Hobbs at D = 10 mm for plate aggregates: 0.69·10^0.41 = 1.77 m/s.
        let v = 0.69 * 10f32.powf(0.41);
        assert!((v - 1.774).abs() < 0.01);
    }

    #[test]
    fn sized_at_its_own_diameter_is_the_same_type_and_follows_the_laws() {
        for t in [-0.5f32, -2.0, -5.0, -8.0, -11.0, -14.0, -19.0, -30.0] {
            for flutter in [0.0f32, 1.0, 2.5] {
                let ft = FlakeType::from_cloud(t, flutter);
                let same = ft.sized(ft.diameter_m);
                // D / D_c − 1 loses digits when A is small (cold clouds): 10⁻⁶ absolute.
                let close = |a: f32, b: f32| (a - b).abs() <= 1e-5 * b.abs() + 1e-6;
                assert_eq!(same.habit, ft.habit);
                assert!(
                    close(same.aggregation, ft.aggregation),
                    "{t}: {same:?} vs {ft:?}"
                );
                assert!(close(same.terminal_speed, ft.terminal_speed), "{t}");
                assert!(close(same.tau, ft.tau) && close(same.drift_per_wind, ft.drift_per_wind));
                assert!(close(same.flutter_sigma, ft.flutter_sigma), "{t} {flutter}");
                // Twice as large: more aggregated, falling faster (Locatelli & Hobbs).
                let big = ft.sized(2.0 * ft.diameter_m);
                assert!(big.aggregation > ft.aggregation && big.terminal_speed > ft.terminal_speed);
                assert!((big.tau - big.terminal_speed / G).abs() < 1e-6);
            }
        }
        // Plate aggregates of 10 mm: 0.69·10^0.41 m/s, A = 9, σ = 0.10 g at flutter 1.
        let p = FlakeType::from_cloud(-2.0, 1.0).sized(0.01);
        assert!((p.aggregation - 9.0).abs() < 1e-4, "{}", p.aggregation);
        assert!((p.terminal_speed - 0.69 * 10f32.powf(0.41)).abs() < 1e-4);
        assert!((p.flutter_sigma - 0.10 * G).abs() < 1e-5);
        // Smaller than one crystal: a single crystal at the crystal speed and flutter.
        let s = FlakeType::from_cloud(-8.0, 1.0).sized(0.2e-3);
        assert_eq!(s.aggregation, 0.0);
        assert_eq!(s.terminal_speed, Habit::Column.crystal_speed());
        assert!((s.flutter_sigma - 0.06 * G).abs() < 1e-6);
    }
}
