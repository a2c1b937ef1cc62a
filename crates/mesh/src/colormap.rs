//! Scalar fields to vertex colours, to look at a function on a mesh (a
//! Laplacian eigenfunction, a descriptor, an error field) in any glTF viewer.
//!
//! Two maps:
//!
//! - [`Colormap::Viridis`]: sequential, perceptually uniform, luminance
//!   increasing from dark purple to yellow (van der Walt and Smith's map, the
//!   matplotlib default). For fields with a meaningful order but no
//!   meaningful zero: distances, areas, descriptor values.
//! - [`Colormap::Coolwarm`]: diverging, blue – near-white – red (Moreland,
//!   "Diverging Color Maps for Scientific Visualization", 2009). For signed
//!   fields whose zero matters: by default the range is symmetric about zero,
//!   so the nodal set of a basis function is the light midpoint.
//!
//! Both are piecewise-linear interpolations in RGB of control points taken
//! from the published tables: 16 evenly spaced entries of matplotlib's
//! 256-entry viridis table (largest deviation from the full table 0.026 per
//! channel) and the 17 even entries of Moreland's 33-entry `CoolWarmFloat33`
//! table (which is itself sampled from a curve interpolated in Msh space).
//!
//! # Colour space
//!
//! The published tables, and so the colours returned here, are
//! **sRGB-encoded** channel values in `[0, 1]` (what a picture of the map
//! shows). glTF's `COLOR_0` attribute is defined in *linear* RGB, and the
//! glTF writer ([`crate::io::gltf`]) stores colours as given, so a glTF viewer
//! shows these colours somewhat lighter and less saturated than the published
//! map. Pass them through [`srgb_to_linear`] first to see the published
//! colours in a glTF viewer; other formats (PLY, OFF, OBJ) conventionally
//! store sRGB and want them unchanged.

/// A colour map: scalar in `[0, 1]` to RGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Colormap {
    /// Sequential, perceptually uniform, monotone luminance: dark purple
    /// `(0.267, 0.005, 0.329)` at 0, teal at ½, yellow `(0.993, 0.906, 0.144)`
    /// at 1.
    #[default]
    Viridis,
    /// Diverging: blue `(0.230, 0.299, 0.754)` at 0, light grey
    /// `(0.865, 0.865, 0.865)` at ½, red `(0.706, 0.016, 0.150)` at 1.
    Coolwarm,
}

/// Colour given to NaN values: mid grey, `[0.5, 0.5, 0.5]`.
pub const NAN_COLOR: [f32; 3] = [0.5, 0.5, 0.5];

/// Viridis at `t = k / 15`, `k = 0..=15` (matplotlib's `_viridis_data`
/// entries `17 k`).
const VIRIDIS: [[f64; 3]; 16] = [
    [0.267004, 0.004874, 0.329415],
    [0.282656, 0.100196, 0.422160],
    [0.277134, 0.185228, 0.489898],
    [0.253935, 0.265254, 0.529983],
    [0.221989, 0.339161, 0.548752],
    [0.190631, 0.407061, 0.556089],
    [0.163625, 0.471133, 0.558148],
    [0.139147, 0.533812, 0.555298],
    [0.120565, 0.596422, 0.543611],
    [0.134692, 0.658636, 0.517649],
    [0.208030, 0.718701, 0.472873],
    [0.327796, 0.773980, 0.406640],
    [0.477504, 0.821444, 0.318195],
    [0.647257, 0.858400, 0.209861],
    [0.824940, 0.884720, 0.106217],
    [0.993248, 0.906157, 0.143936],
];

/// Moreland's cool-warm map at `t = k / 16`, `k = 0..=16` (the even rows of
/// `CoolWarmFloat33`).
const COOLWARM: [[f64; 3]; 17] = [
    [0.229805700, 0.298717966, 0.753683153],
    [0.303868910, 0.406535296, 0.844958670],
    [0.383013340, 0.509419040, 0.917387822],
    [0.466667080, 0.604562568, 0.968154911],
    [0.552953156, 0.688929332, 0.995375608],
    [0.639176211, 0.759599947, 0.998151185],
    [0.722193294, 0.813952739, 0.976574709],
    [0.798691636, 0.849786142, 0.931688648],
    [0.865395197, 0.865410210, 0.865395561],
    [0.924127593, 0.827384882, 0.774508472],
    [0.958852946, 0.769767752, 0.678007945],
    [0.969954137, 0.694266682, 0.579375448],
    [0.958003065, 0.602842431, 0.481775914],
    [0.923944917, 0.497308560, 0.387970225],
    [0.869186849, 0.378313092, 0.300267182],
    [0.795631745, 0.241283790, 0.220525627],
    [0.705673158, 0.015556160, 0.150232812],
];

impl Colormap {
    /// The colour at `t`: `t` is clamped to `[0, 1]`; NaN gives [`NAN_COLOR`].
    /// Channels are sRGB-encoded, in `[0, 1]`.
    pub fn eval(self, t: f64) -> [f32; 3] {
        if t.is_nan() {
            return NAN_COLOR;
        }
        let table: &[[f64; 3]] = match self {
            Colormap::Viridis => &VIRIDIS,
            Colormap::Coolwarm => &COOLWARM,
        };
        let segments = table.len() - 1;
        let s = t.clamp(0.0, 1.0) * segments as f64;
        // `s` is in [0, segments]; the last knot belongs to the last segment.
        let k = (s.floor() as usize).min(segments - 1);
        let f = s - k as f64;
        let (a, b) = (table[k], table[k + 1]);
        [0, 1, 2].map(|c| (a[c] + f * (b[c] - a[c])) as f32)
    }

    /// The range [`map_scalars`] uses when none is given: `(min, max)` of the
    /// finite values for [`Viridis`](Colormap::Viridis), `(−m, m)` with
    /// `m = max |v|` over the finite values for
    /// [`Coolwarm`](Colormap::Coolwarm). `(0, 0)` when no value is finite.
    pub fn default_range(self, values: &[f64]) -> (f64, f64) {
        let mut finite = values.iter().copied().filter(|v| v.is_finite());
        let Some(first) = finite.next() else {
            return (0.0, 0.0);
        };
        match self {
            Colormap::Viridis => finite.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v))),
            Colormap::Coolwarm => {
                let m = finite.fold(first.abs(), |m, v| m.max(v.abs()));
                (-m, m)
            }
        }
    }
}

/// One colour per value: `values[i]` is mapped linearly from `range` to
/// `[0, 1]` (then clamped) and through `map`.
///
/// - `range`: the values shown at the two ends of the map; values outside
///   it get the end colours. `None` uses [`Colormap::default_range`]
///   (min..max for viridis, symmetric `±max|v|` for coolwarm, so zero is the
///   light midpoint). A reversed range (`lo > hi`) reverses the map.
/// - A degenerate range (`lo == hi`, for example a constant field) maps
///   values equal to it to the middle colour, values below to the first and
///   values above to the last colour.
/// - NaN maps to [`NAN_COLOR`] (mid grey); `±∞` to the end colours (they are
///   left out of the default range).
///
/// Colours are sRGB-encoded; see the [module documentation](self) about
/// glTF's linear `COLOR_0`.
///
/// # Panics
/// If a bound of `range` is not finite (a programmer error).
pub fn map_scalars(values: &[f64], map: Colormap, range: Option<(f64, f64)>) -> Vec<[f32; 3]> {
    let (lo, hi) = range.unwrap_or_else(|| map.default_range(values));
    assert!(
        lo.is_finite() && hi.is_finite(),
        "colour map range ({lo}, {hi}) must be finite"
    );
    values
        .iter()
        .map(|&v| {
            if v.is_nan() {
                return NAN_COLOR;
            }
            map.eval(normalize(v, lo, hi - lo))
        })
        .collect()
}

/// The position of `v` in the colour range starting at `lo` of signed
/// `width` (`hi − lo`): `(v − lo) / width`, not clamped; a degenerate range
/// (`width` = 0) gives 0, ½ or 1 for values below, at or above `lo`; `±∞`
/// the end of the range it points to (a reversed range maps +∞ to the same
/// end as large values); NaN stays NaN. The rule of [`map_scalars`], shared
/// with the renderer's per-pixel interpolation.
pub fn normalize(v: f64, lo: f64, width: f64) -> f64 {
    if v.is_nan() {
        f64::NAN
    } else if width == 0.0 {
        match v.partial_cmp(&lo) {
            Some(std::cmp::Ordering::Less) => 0.0,
            Some(std::cmp::Ordering::Greater) => 1.0,
            _ => 0.5,
        }
    } else if v.is_infinite() {
        if (v > 0.0) == (width > 0.0) { 1.0 } else { 0.0 }
    } else {
        (v - lo) / width
    }
}

/// Converts an sRGB-encoded colour (what [`map_scalars`] returns) to linear
/// RGB (what glTF's `COLOR_0` holds), with the exact sRGB transfer function
/// (IEC 61966-2-1). Channels are clamped to `[0, 1]` first; NaN becomes 0.
pub fn srgb_to_linear(color: [f32; 3]) -> [f32; 3] {
    color.map(|c| {
        let c = if c.is_nan() {
            0.0
        } else {
            f64::from(c).clamp(0.0, 1.0)
        };
        let l = if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        };
        l as f32
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f32; 3], b: [f32; 3], tol: f32) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol)
    }

    /// Relative luminance (Rec. 709 weights on linear RGB).
    fn luminance(c: [f32; 3]) -> f64 {
        let [r, g, b] = srgb_to_linear(c).map(f64::from);
        0.2126 * r + 0.7152 * g + 0.0722 * b
    }

    #[test]
    fn endpoints_match_the_published_tables() {
        assert_eq!(Colormap::Viridis.eval(0.0), [0.267004, 0.004874, 0.329415]);
        assert_eq!(Colormap::Viridis.eval(1.0), [0.993248, 0.906157, 0.143936]);
        let published = |c: [f64; 3]| c.map(|x| x as f32);
        assert_eq!(
            Colormap::Coolwarm.eval(0.0),
            published([0.2298057, 0.298717966, 0.753683153])
        );
        assert_eq!(
            Colormap::Coolwarm.eval(1.0),
            published([0.705673158, 0.01555616, 0.150232812])
        );
        assert_eq!(
            Colormap::Coolwarm.eval(0.5),
            published([0.865395197, 0.86541021, 0.865395561])
        );
        // matplotlib's viridis entry 128 (t = 128/255) is (0.127568, 0.566949, 0.550556).
        assert!(close(
            Colormap::Viridis.eval(128.0 / 255.0),
            [0.127568, 0.566949, 0.550556],
            0.01
        ));
        // Out of range clamps.
        assert_eq!(Colormap::Viridis.eval(-3.0), Colormap::Viridis.eval(0.0));
        assert_eq!(Colormap::Coolwarm.eval(7.0), Colormap::Coolwarm.eval(1.0));
    }

    #[test]
    fn viridis_luminance_is_monotone() {
        let n = 2000;
        let l: Vec<f64> = (0..=n)
            .map(|i| luminance(Colormap::Viridis.eval(i as f64 / n as f64)))
            .collect();
        for w in l.windows(2) {
            assert!(
                w[1] > w[0],
                "luminance not increasing: {} then {}",
                w[0],
                w[1]
            );
        }
    }

    #[test]
    fn coolwarm_is_symmetric() {
        // Mirror points have (nearly) equal luminance and opposite hue: the
        // published map is symmetric in lightness.
        for i in 0..=50 {
            let t = i as f64 / 100.0;
            let (a, b) = (Colormap::Coolwarm.eval(t), Colormap::Coolwarm.eval(1.0 - t));
            assert!(
                (luminance(a) - luminance(b)).abs() < 0.03,
                "t = {t}: {a:?} vs {b:?}"
            );
            if t < 0.45 {
                assert!(
                    a[2] > a[0] && b[0] > b[2],
                    "t = {t}: cool side blue, warm side red"
                );
            }
        }
        // The default range is symmetric, so ±v map to mirror colours and 0 to the midpoint.
        let values = [-2.0, -1.0, 0.0, 0.5, 1.0];
        let c = map_scalars(&values, Colormap::Coolwarm, None);
        assert_eq!(c[0], Colormap::Coolwarm.eval(0.0));
        assert_eq!(c[2], Colormap::Coolwarm.eval(0.5));
        assert_eq!(c[1], Colormap::Coolwarm.eval(0.25));
        assert_eq!(c[4], Colormap::Coolwarm.eval(0.75));
        assert_eq!(Colormap::Coolwarm.default_range(&values), (-2.0, 2.0));
    }

    #[test]
    fn nan_and_infinities() {
        let values = [f64::NAN, 1.0, 3.0, f64::INFINITY, f64::NEG_INFINITY];
        let c = map_scalars(&values, Colormap::Viridis, None);
        assert_eq!(c[0], NAN_COLOR);
        assert_eq!(c[1], Colormap::Viridis.eval(0.0));
        assert_eq!(c[2], Colormap::Viridis.eval(1.0));
        assert_eq!(c[3], Colormap::Viridis.eval(1.0));
        assert_eq!(c[4], Colormap::Viridis.eval(0.0));
        assert_eq!(Colormap::Viridis.default_range(&values), (1.0, 3.0));
        assert_eq!(Colormap::Coolwarm.eval(f64::NAN), NAN_COLOR);
        // Nothing finite: everything NaN is grey, no panic.
        assert_eq!(
            map_scalars(&[f64::NAN; 3], Colormap::Coolwarm, None),
            vec![NAN_COLOR; 3]
        );
        assert!(map_scalars(&[], Colormap::Viridis, None).is_empty());
    }

    #[test]
    fn constant_field_is_the_middle_colour() {
        let mid = Colormap::Viridis.eval(0.5);
        assert_eq!(
            map_scalars(&[4.0; 5], Colormap::Viridis, None),
            vec![mid; 5]
        );
        let zero = map_scalars(&[0.0; 3], Colormap::Coolwarm, None);
        assert_eq!(zero, vec![Colormap::Coolwarm.eval(0.5); 3]);
        // A degenerate explicit range splits below / at / above.
        let c = map_scalars(&[1.0, 2.0, 3.0], Colormap::Viridis, Some((2.0, 2.0)));
        assert_eq!(
            c,
            vec![
                Colormap::Viridis.eval(0.0),
                mid,
                Colormap::Viridis.eval(1.0)
            ]
        );
    }

    #[test]
    fn explicit_and_reversed_ranges() {
        let c = map_scalars(
            &[0.0, 5.0, 10.0, 20.0],
            Colormap::Viridis,
            Some((0.0, 10.0)),
        );
        assert_eq!(c[0], Colormap::Viridis.eval(0.0));
        assert_eq!(c[1], Colormap::Viridis.eval(0.5));
        assert_eq!(c[3], Colormap::Viridis.eval(1.0));
        let r = map_scalars(
            &[0.0, 10.0, f64::INFINITY],
            Colormap::Viridis,
            Some((10.0, 0.0)),
        );
        assert_eq!(r[0], Colormap::Viridis.eval(1.0));
        assert_eq!(r[1], Colormap::Viridis.eval(0.0));
        assert_eq!(r[2], Colormap::Viridis.eval(0.0));
    }

    #[test]
    #[should_panic(expected = "must be finite")]
    fn non_finite_range_panics() {
        let _ = map_scalars(&[1.0], Colormap::Viridis, Some((0.0, f64::NAN)));
    }

    #[test]
    fn srgb_conversion() {
        assert_eq!(srgb_to_linear([0.0, 1.0, f32::NAN]), [0.0, 1.0, 0.0]);
        let [m, _, _] = srgb_to_linear([0.5, 0.0, 0.0]);
        assert!((m - 0.214_041).abs() < 1e-5);
        // All map outputs stay in [0, 1].
        for i in 0..=100 {
            for map in [Colormap::Viridis, Colormap::Coolwarm] {
                let c = map.eval(i as f64 / 100.0);
                assert!(c.iter().all(|x| (0.0..=1.0).contains(x)));
            }
        }
    }
}
