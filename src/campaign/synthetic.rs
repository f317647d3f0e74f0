//! A synthetic sharded campaign for the data-path benchmark (`wvb bench --data N`): the finished
//! shard files of the embedded quickstart campaign with made-up samples, written by the store
//! itself ([`Store::write_batch`], [`Store::finish`]) and with the campaign's own table builder,
//! provenance and `scenario.json`, so `wvb merge`, `wvb fit` and `wvb report` see exactly what a
//! Slurm array of real shards leaves behind — only the numbers are drawn instead of simulated.
//!
//! Sample i draws from `shared::seed::rng(derive(seed, SYNTHETIC, i))`: about 1.5 % of the
//! windows are empty, 0.1 % of the samples did not converge (below the default 1 % limit), the
//! others get per response a static peak and a (1 + I) from a GEV(1.08, 0.04, −0.1) (the shape of
//! simulated impact factors; docs/stats.md), the dynamic peak being their product.

use std::path::Path;

use anyhow::{bail, Result};
use rand::RngExt;

use super::store::{self, Shard, ShardInfo, Store};
use super::{Campaign, Overrides, ScenarioRecord, SCENARIO_FILE};
use crate::output::samples::{RowPeaks, SampleRecord, SampleStatus};
use crate::scenario::Scenario;
use crate::shared::seed::{derive, rng, SAMPLE};
use crate::stats::dist::{open_unit, ContinuousDistribution, Gev};

/// Purpose tag of the synthetic samples' streams ("SYNTHET\0" in ASCII).
const SYNTHETIC: u64 = 0x5359_4e54_4845_5400;

/// Samples per part file written by the generator (a real run writes `[campaign] batch`; the
/// shard file, sorted, is the same whatever the batches).
const PART_SAMPLES: u64 = 2000;

/// What [`write_synthetic`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticCampaign {
    pub samples: u64,
    pub rows: u64,
    pub shards: u64,
    /// Responses (rows) per sample.
    pub responses: u64,
}

/// Writes the finished shards `0..shards` of a quickstart campaign of about `rows` sample rows
/// (rounded up to whole samples) into `out`, which must not hold a campaign yet.
pub fn write_synthetic(out: &Path, rows: u64, shards: u64, seed: u64) -> Result<SyntheticCampaign> {
    if rows == 0 || shards == 0 {
        bail!("a synthetic campaign needs at least one row and one shard");
    }
    if out.exists() && std::fs::read_dir(out)?.next().is_some() {
        bail!(
            "{} is not empty: the synthetic campaign needs an empty or new directory",
            out.display()
        );
    }
    let probe = Scenario::embedded_quickstart()?
        .bridge
        .response_points()
        .len() as u64;
    // two quantities (displacement, moment) per response point
    let responses = 2 * probe.max(1);
    let samples = rows.div_ceil(responses);
    if shards > samples {
        bail!("{shards} shards for {samples} samples: give fewer shards or more rows");
    }
    let ov = Overrides {
        samples: Some(samples),
        seed: Some(seed),
        out: Some(out.to_path_buf()),
        shard: Some(Shard {
            index: 0,
            count: shards,
        }),
        quiet: true,
        ..Default::default()
    };
    let mut c = Campaign::new(Scenario::embedded_quickstart()?, &ov)?;
    if c.labels.len() as u64 != responses {
        bail!(
            "the quickstart has {} responses, expected {responses}",
            c.labels.len()
        );
    }
    crate::shared::fsio::create_dir_all(out)?;
    store::write_json(&out.join(SCENARIO_FILE), &ScenarioRecord::of(&c.facts))?;
    for k in 0..shards {
        c.run.shard = Shard {
            index: k,
            count: shards,
        };
        let start_time = crate::shared::civil::utc_now();
        let (st, _) = Store::open(out, c.run.clone(), false)?;
        let (a, b) = c.run.shard.range(samples);
        let mut cpu = 0.0;
        let mut lo = a;
        while lo < b {
            let hi = (lo + PART_SAMPLES).min(b);
            let batch: Vec<SampleRecord> = (lo..hi)
                .map(|i| synthetic_sample(seed, i, responses as usize))
                .collect();
            cpu += batch.iter().map(|s| s.cpu_s).sum::<f64>();
            st.write_batch(&c.rows(&batch))?;
            lo = hi;
        }
        let mut info = ShardInfo {
            run: c.run.clone(),
            first_sample: a,
            end_sample: b,
            rows: 0,
            threads: 1,
            start_time,
            end_time: crate::shared::civil::utc_now(),
            elapsed_s: cpu,
            cpu_s: cpu,
            computed_samples: b - a,
        };
        st.finish(&mut info)?;
    }
    Ok(SyntheticCampaign {
        samples,
        rows: samples * responses,
        shards,
        responses,
    })
}

/// Synthetic sample `i` with `responses` peaks (see the module docs).
fn synthetic_sample(seed: u64, i: u64, responses: usize) -> SampleRecord {
    let mut r = rng(derive(seed, SYNTHETIC, i));
    let u = open_unit(&mut r);
    let n_vehicles = if u < 0.015 {
        0
    } else {
        r.random_range(1..13u32)
    };
    let n_axles_total = (0..n_vehicles).map(|_| r.random_range(2..7u32)).sum();
    let mut s = SampleRecord {
        sample_id: i,
        seed: derive(seed, SAMPLE, i),
        window_start_s: 100.0 * (i % 864) as f64,
        n_vehicles,
        n_axles_total,
        mean_speed_mps: f64::NAN,
        status: SampleStatus::Ok,
        message: String::new(),
        cpu_s: 0.05 + 0.1 * open_unit(&mut r),
        mean_iterations: f64::NAN,
        max_body_acc_mps2: f64::NAN,
        vehicles: None,
        rail: None,
        peaks: vec![RowPeaks::default(); responses],
        wind: None,
    };
    if n_vehicles == 0 {
        s.status = SampleStatus::Empty;
        return s;
    }
    s.mean_speed_mps = 15.0 + 15.0 * open_unit(&mut r);
    s.mean_iterations = 2.0 + open_unit(&mut r);
    s.max_body_acc_mps2 = 0.2 + 0.8 * open_unit(&mut r);
    if u > 0.999 {
        s.status = SampleStatus::NotConverged;
        s.message = "coupling not converged at t = 12.34 s (synthetic)".into();
        return s;
    }
    let gev = Gev::new(1.08, 0.04, -0.1).expect("valid GEV parameters");
    for (j, p) in s.peaks.iter_mut().enumerate() {
        // displacements (even responses, m) and moments (odd, N·m) per loaded vehicle
        let scale = if j % 2 == 0 { 2e-3 } else { 4e6 };
        let st = scale * n_vehicles as f64 * (0.5 + open_unit(&mut r));
        *p = RowPeaks {
            static_peak: st,
            dynamic_peak: st * gev.ppf(open_unit(&mut r)),
            t_dynamic_peak_s: 100.0 * open_unit(&mut r),
        };
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synthetic_samples_are_reproducible_and_plausible() {
        let a = synthetic_sample(7, 42, 6);
        assert_eq!(a, synthetic_sample(7, 42, 6));
        assert_ne!(a, synthetic_sample(7, 43, 6));
        let n = 4000;
        let all: Vec<SampleRecord> = (0..n).map(|i| synthetic_sample(1, i, 6)).collect();
        let empty = all
            .iter()
            .filter(|s| s.status == SampleStatus::Empty)
            .count();
        // 1.5 % of 4000 = 60 expected; ±5σ of a binomial (σ ≈ 7.7)
        assert!((22..=98).contains(&empty), "{empty} empty windows");
        for s in all.iter().filter(|s| s.status == SampleStatus::Ok) {
            for p in &s.peaks {
                let f = p.dynamic_peak / p.static_peak;
                // the GEV(1.08, 0.04, −0.1) support ends at 1.08 + 0.04/0.1 = 1.48
                assert!(f > 0.5 && f < 1.48, "(1 + I) = {f}");
            }
        }
    }
}
