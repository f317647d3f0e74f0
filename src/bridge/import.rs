//! Modal bases exported from other FE programs.
//!
//! JSON (one file):
//! ```json
//! { "units": "SI",
//!   "modes": [ { "frequency_hz": 4.78, "damping_ratio": 0.01, "modal_mass": 1.0 } ],
//!   "deck": { "x": [0.0, 1.25], "vertical": [[0.0, 0.01]], "lateral": [[...]], "torsion": [[...]] },
//!   "deck_mass_per_length": 2303.0,
//!   "response_points": [ { "name": "A", "span": "1", "x": 12.5,
//!                          "displacement": [-0.0186], "moment": [1.2e5] } ] }
//! ```
//! CSV (a directory): `modes.csv` with `mode,frequency_hz[,damping_ratio][,modal_mass]`;
//! `deck.csv` with `mode,x,vertical[,lateral][,torsion]`; `responses.csv` with
//! `point,span,x,quantity,mode,value`. Modes are numbered from 1. A response point may also give
//! `lateral` (+Y, m) and `torsion` (about +X, rad) values per mode.
//!
//! Shapes are per unit modal coordinate of mass-normalised modes (φᵀMφ = 1 kg·m²), in m (and rad
//! for torsion); `displacement` response values use wvb's sign (deflection positive downward) and
//! `moment` values are sagging-positive N·m. When a response point has no `displacement` it is
//! taken from the deck shape. Deck slopes are estimated by finite differences of the stations.
//! Checks on load: sizes, finite values, increasing frequencies and stations, `modal_mass` = 1
//! (±1 %), and — with `deck_mass_per_length` — that the deck's share of each modal mass,
//! ∫μ(w² + v²)dX, does not exceed 1 (shapes in mm or unnormalised fail this).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{bail, Context, Result};

use crate::shared::text::{read_text, split_fields};
use serde::Deserialize;

use super::modal::{
    Damping, DeckShapes, ModalBasis, ModeDirection, ModeInfo, Quantity, ResponseShape, Symmetry,
};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModeRow {
    frequency_hz: f64,
    damping_ratio: Option<f64>,
    modal_mass: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct DeckRows {
    x: Vec<f64>,
    vertical: Vec<Vec<f64>>,
    #[serde(default)]
    lateral: Vec<Vec<f64>>,
    #[serde(default)]
    torsion: Vec<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PointRow {
    name: String,
    #[serde(default)]
    span: String,
    x: f64,
    displacement: Option<Vec<f64>>,
    moment: Option<Vec<f64>>,
    #[serde(default)]
    lateral: Option<Vec<f64>>,
    #[serde(default)]
    torsion: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BasisFile {
    #[serde(default = "si")]
    units: String,
    modes: Vec<ModeRow>,
    deck: DeckRows,
    deck_mass_per_length: Option<f64>,
    #[serde(default)]
    response_points: Vec<PointRow>,
}

fn si() -> String {
    "SI".into()
}

/// Loads a JSON file or a CSV directory.
pub fn load(path: &Path, damping: &Damping) -> Result<ModalBasis> {
    let file = if path.is_dir() {
        read_csv_dir(path)?
    } else {
        let text = read_text(path)?;
        serde_json::from_str::<BasisFile>(&text)
            .with_context(|| format!("{}: not a valid modal basis file", path.display()))?
    };
    build(file, damping)
}

fn build(f: BasisFile, damping: &Damping) -> Result<ModalBasis> {
    if f.units != "SI" {
        bail!("units = \"{}\": only \"SI\" (m, Hz, N·m, per unit modal coordinate) is accepted; convert the file", f.units);
    }
    let nm = f.modes.len();
    if nm == 0 {
        bail!("no modes in the file");
    }
    let mut prev = 0.0;
    for (i, m) in f.modes.iter().enumerate() {
        if !(m.frequency_hz > 0.0 && m.frequency_hz.is_finite()) {
            bail!(
                "mode {}: frequency_hz must be positive, got {}",
                i + 1,
                m.frequency_hz
            );
        }
        if m.frequency_hz < prev {
            bail!(
                "mode {}: frequencies must be in increasing order ({} Hz after {} Hz)",
                i + 1,
                m.frequency_hz,
                prev
            );
        }
        prev = m.frequency_hz;
        if let Some(mm) = m.modal_mass {
            if (mm - 1.0).abs() > 0.01 {
                bail!("mode {}: modal_mass = {mm}, but shapes must be mass-normalised (φᵀMφ = 1): divide mode {} by √{mm}", i + 1, i + 1);
            }
        }
    }
    let d = &f.deck;
    let ns = d.x.len();
    if ns < 2 {
        bail!("deck.x needs at least two stations");
    }
    if d.x.windows(2).any(|w| w[1] <= w[0]) || d.x.iter().any(|x| !x.is_finite()) {
        bail!("deck.x must be finite and strictly increasing");
    }
    let check = |name: &str, a: &Vec<Vec<f64>>, required: bool| -> Result<()> {
        if a.is_empty() && !required {
            return Ok(());
        }
        if a.len() != nm {
            bail!("deck.{name} has {} modes, expected {nm}", a.len());
        }
        for (i, row) in a.iter().enumerate() {
            if row.len() != ns {
                bail!(
                    "deck.{name}[mode {}] has {} values, expected one per station ({ns})",
                    i + 1,
                    row.len()
                );
            }
            if row.iter().any(|v| !v.is_finite()) {
                bail!("deck.{name}[mode {}] has a non-finite value", i + 1);
            }
        }
        Ok(())
    };
    check("vertical", &d.vertical, true)?;
    check("lateral", &d.lateral, false)?;
    check("torsion", &d.torsion, false)?;
    let get = |a: &Vec<Vec<f64>>, n: usize, k: usize| if a.is_empty() { 0.0 } else { a[n][k] };
    let slope = |a: &Vec<Vec<f64>>, n: usize, k: usize| {
        let (i, j) = if k == 0 {
            (0, 1)
        } else if k == ns - 1 {
            (ns - 2, ns - 1)
        } else {
            (k - 1, k + 1)
        };
        (get(a, n, j) - get(a, n, i)) / (d.x[j] - d.x[i])
    };
    if let Some(mu) = f.deck_mass_per_length {
        for n in 0..nm {
            let mut e = 0.0;
            for k in 0..ns - 1 {
                let h = d.x[k + 1] - d.x[k];
                let sq = |k: usize| get(&d.vertical, n, k).powi(2) + get(&d.lateral, n, k).powi(2);
                e += mu * h * 0.5 * (sq(k) + sq(k + 1));
            }
            if e > 1.05 {
                bail!(
                    "mode {}: the deck alone carries ∫μφ²dX = {e:.3} > 1 of a unit modal mass: the shapes are not mass-normalised, or not in metres",
                    n + 1
                );
            }
        }
    }
    let deck = DeckShapes::new(d.x.clone(), nm, |k, c, n| match c {
        0 => get(&d.vertical, n, k),
        1 => slope(&d.vertical, n, k),
        2 => get(&d.lateral, n, k),
        3 => slope(&d.lateral, n, k),
        _ => get(&d.torsion, n, k),
    });
    let omega: Vec<f64> = f
        .modes
        .iter()
        .map(|m| 2.0 * std::f64::consts::PI * m.frequency_hz)
        .collect();
    let zeta = if f.modes.iter().all(|m| m.damping_ratio.is_some()) {
        f.modes.iter().map(|m| m.damping_ratio.unwrap()).collect()
    } else {
        damping.ratios(&omega)?
    };
    let mut responses = Vec::new();
    for p in &f.response_points {
        let Some(loc) = deck.locate(p.x) else {
            bail!("response point `{}` at X = {} is off the deck", p.name, p.x);
        };
        let disp = match &p.displacement {
            Some(v) => v.clone(),
            None => {
                let (mut phi, mut dphi) = (vec![0.0; nm], vec![0.0; nm]);
                deck.vertical(loc, 0.0, &mut phi, &mut dphi);
                phi.iter().map(|v| -v).collect()
            }
        };
        for (q, vals) in [
            (Quantity::Displacement, Some(disp)),
            (Quantity::Moment, p.moment.clone()),
            (Quantity::Lateral, p.lateral.clone()),
            (Quantity::Torsion, p.torsion.clone()),
        ] {
            let Some(vals) = vals else { continue };
            if vals.len() != nm || vals.iter().any(|v| !v.is_finite()) {
                bail!(
                    "response point `{}`: {} needs {nm} finite values (one per mode)",
                    p.name,
                    q.as_str()
                );
            }
            responses.push(ResponseShape {
                point: p.name.clone(),
                span: p.span.clone(),
                x: p.x,
                quantity: q,
                values: vals,
            });
        }
    }
    let modes = (0..nm)
        .map(|n| {
            let mut fr = [0.0, 0.0, 0.0, 0.0];
            for k in 0..ns {
                fr[1] += get(&d.lateral, n, k).powi(2);
                fr[2] += get(&d.vertical, n, k).powi(2);
                fr[3] += get(&d.torsion, n, k).powi(2) * 25.0; // θ·(5 m) as an edge displacement
            }
            let t: f64 = fr.iter().sum::<f64>().max(f64::MIN_POSITIVE);
            fr.iter_mut().for_each(|v| *v /= t);
            let dir = ModeDirection::dominant(&fr);
            ModeInfo {
                frequency_hz: f.modes[n].frequency_hz,
                direction: dir,
                symmetry: Symmetry::Mixed,
                fractions: fr,
            }
        })
        .collect();
    Ok(ModalBasis {
        omega,
        zeta,
        deck,
        responses,
        modes,
    })
}

/// Reads the three CSV files of a directory into the JSON structure.
fn read_csv_dir(dir: &Path) -> Result<BasisFile> {
    let rows = |name: &str, required: bool| -> Result<Vec<(usize, BTreeMap<String, String>)>> {
        let p = dir.join(name);
        if !p.exists() {
            if required {
                bail!("{} is missing", p.display());
            }
            return Ok(vec![]);
        }
        let text = read_text(&p)?;
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
        let Some((h, head)) = lines.next() else {
            bail!("{} is empty", p.display())
        };
        let split = |i: usize, l: &str| -> Result<Vec<String>> {
            Ok(split_fields(l)
                .map_err(|e| anyhow::anyhow!("{}:{}: {e}", p.display(), i + 1))?
                .into_iter()
                .map(|f| f.into_owned())
                .collect())
        };
        let cols: Vec<String> = split(h, head)?;
        let mut out = Vec::new();
        for (i, l) in lines {
            let vals = split(i, l)?;
            if vals.len() != cols.len() {
                bail!(
                    "{}:{}: {} fields, the header has {}",
                    p.display(),
                    i + 1,
                    vals.len(),
                    cols.len()
                );
            }
            out.push((i + 1, cols.iter().cloned().zip(vals).collect()));
        }
        Ok(out)
    };
    let num = |file: &str,
               line: usize,
               row: &BTreeMap<String, String>,
               key: &str|
     -> Result<Option<f64>> {
        match row.get(key) {
            None => Ok(None),
            Some(s) if s.is_empty() => Ok(None),
            Some(s) => s.parse::<f64>().map(Some).map_err(|_| {
                anyhow::anyhow!("{file}:{line}: column `{key}`: `{s}` is not a number")
            }),
        }
    };
    let req = |file: &str, line: usize, row: &BTreeMap<String, String>, key: &str| -> Result<f64> {
        num(file, line, row, key)?
            .ok_or_else(|| anyhow::anyhow!("{file}:{line}: column `{key}` is missing"))
    };
    let mode_idx =
        |file: &str, line: usize, row: &BTreeMap<String, String>, nm: usize| -> Result<usize> {
            let m = req(file, line, row, "mode")?;
            if m < 1.0 || m.fract() != 0.0 || (nm > 0 && m as usize > nm) {
                bail!("{file}:{line}: mode {m} is not in 1..={nm}");
            }
            Ok(m as usize - 1)
        };
    let mut modes = Vec::new();
    for (line, r) in rows("modes.csv", true)? {
        let n = mode_idx("modes.csv", line, &r, 0)?;
        if n != modes.len() {
            bail!("modes.csv:{line}: modes must be listed 1, 2, 3, … in order");
        }
        modes.push(ModeRow {
            frequency_hz: req("modes.csv", line, &r, "frequency_hz")?,
            damping_ratio: num("modes.csv", line, &r, "damping_ratio")?,
            modal_mass: num("modes.csv", line, &r, "modal_mass")?,
        });
    }
    let nm = modes.len();
    let deck_rows = rows("deck.csv", true)?;
    let mut xs: Vec<f64> = Vec::new();
    for (line, r) in &deck_rows {
        let x = req("deck.csv", *line, r, "x")?;
        if !xs.contains(&x) {
            xs.push(x);
        }
    }
    xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let ns = xs.len();
    let mut deck = DeckRows {
        x: xs.clone(),
        vertical: vec![vec![f64::NAN; ns]; nm],
        ..Default::default()
    };
    let has = |k: &str| deck_rows.first().is_some_and(|(_, r)| r.contains_key(k));
    if has("lateral") {
        deck.lateral = vec![vec![f64::NAN; ns]; nm];
    }
    if has("torsion") {
        deck.torsion = vec![vec![f64::NAN; ns]; nm];
    }
    for (line, r) in &deck_rows {
        let n = mode_idx("deck.csv", *line, r, nm)?;
        let k = xs
            .iter()
            .position(|&v| v == req("deck.csv", *line, r, "x").unwrap())
            .unwrap();
        deck.vertical[n][k] = req("deck.csv", *line, r, "vertical")?;
        if !deck.lateral.is_empty() {
            deck.lateral[n][k] = req("deck.csv", *line, r, "lateral")?;
        }
        if !deck.torsion.is_empty() {
            deck.torsion[n][k] = req("deck.csv", *line, r, "torsion")?;
        }
    }
    let mut points: Vec<PointRow> = Vec::new();
    for (line, r) in rows("responses.csv", false)? {
        let name = r.get("point").cloned().unwrap_or_default();
        let n = mode_idx("responses.csv", line, &r, nm)?;
        let x = req("responses.csv", line, &r, "x")?;
        let v = req("responses.csv", line, &r, "value")?;
        let q = r.get("quantity").map(|s| s.as_str()).unwrap_or("");
        let idx = match points.iter().position(|p| p.name == name) {
            Some(i) => i,
            None => {
                points.push(PointRow {
                    name: name.clone(),
                    span: r.get("span").cloned().unwrap_or_default(),
                    x,
                    displacement: None,
                    moment: None,
                    lateral: None,
                    torsion: None,
                });
                points.len() - 1
            }
        };
        let slot = match q {
            "displacement" => &mut points[idx].displacement,
            "moment" => &mut points[idx].moment,
            "lateral" => &mut points[idx].lateral,
            "torsion" => &mut points[idx].torsion,
            other => {
                bail!("responses.csv:{line}: quantity `{other}` must be `displacement`, `moment`, `lateral` or `torsion`")
            }
        };
        slot.get_or_insert_with(|| vec![f64::NAN; nm])[n] = v;
    }
    Ok(BasisFile {
        units: "SI".into(),
        modes,
        deck,
        deck_mass_per_length: None,
        response_points: points,
    })
}

/// Writes a basis in the JSON import format (deck slopes are not stored: import re-estimates
/// them from the stations).
pub fn to_json(basis: &ModalBasis) -> serde_json::Value {
    let nm = basis.n_modes();
    let ns = basis.deck.x.len();
    let comp = |c: usize| -> Vec<Vec<f64>> {
        (0..nm)
            .map(|n| (0..ns).map(|k| basis.deck.station(k, n)[c]).collect())
            .collect()
    };
    let mut points: Vec<serde_json::Value> = Vec::new();
    for r in &basis.responses {
        let key = r.quantity.as_str();
        match points.iter_mut().find(|p| p["name"] == r.point.as_str()) {
            Some(p) => p[key] = serde_json::json!(r.values),
            None => points.push(
                serde_json::json!({ "name": r.point, "span": r.span, "x": r.x, key: r.values }),
            ),
        }
    }
    serde_json::json!({
        "units": "SI",
        "modes": (0..nm).map(|n| serde_json::json!({
            "frequency_hz": basis.omega[n] / (2.0 * std::f64::consts::PI),
            "damping_ratio": basis.zeta[n],
            "modal_mass": 1.0,
        })).collect::<Vec<_>>(),
        "deck": { "x": basis.deck.x, "vertical": comp(0), "lateral": comp(2), "torsion": comp(4) },
        "response_points": points,
    })
}
