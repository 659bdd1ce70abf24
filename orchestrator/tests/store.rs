//! The job store: atomic claims under concurrent claimers on one database file, idempotent
//! ingestion, jobs shared between sweeps, and refusal of files that are not sweep databases.

use orchestrator::identity::{JobParams, TargetParams};
use orchestrator::ingest::Observables;
use orchestrator::store::{NewJob, Outcome, Owner, Store};
use std::collections::HashSet;

fn job(np: u32, v: f64) -> NewJob {
    let target = TargetParams { side_m: 2e-5, height_m: 2e-5, filling: 0.36, seed: 1, extra_args: vec![] };
    let params = JobParams {
        target: target.clone(),
        np,
        v_m_s: v,
        shift_x_m: 0.0,
        shift_y_m: 0.0,
        seed: 1,
        steps: 100,
        dt_s: 5e-11,
        extra_args: vec![],
    };
    NewJob {
        hash: params.hash(1),
        params_json: params.canonical_json(1),
        params,
        target_hash: target.hash(1),
        target_json: target.canonical_json(1),
        position: i64::from(np) * 1000 + v as i64,
        impact_index: 0,
        spectrum: false,
        snapshot: false,
        max_attempts: 3,
    }
}

fn rt() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread().worker_threads(4).enable_all().build().unwrap()
}

async fn new_sweep(store: &Store, name: &str, jobs: &[NewJob]) -> i64 {
    let id = store.upsert_sweep(name, "x.toml", "sha", "toml", 1, "test").await.unwrap();
    store.register_jobs(id, jobs).await.unwrap();
    id
}

fn obs(volume: f64) -> Observables {
    Observables { impact_energy_j: 1e-12, volume_m3: volume, depth_m: 1e-5, radius_m: 1e-5, ejecta_yield: 10.0, ..Default::default() }
}

#[test]
fn concurrent_claimers_never_get_the_same_job() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("claims.sqlite");
    rt().block_on(async {
        let store = Store::create(&path).await.unwrap();
        let jobs: Vec<NewJob> = (1..=20).flat_map(|np| (1..=15).map(move |v| job(np, f64::from(v)))).collect();
        let sweep = new_sweep(&store, "claims", &jobs).await;
        // Eight claimers, each with its own connection pool (as separate orchestrators would be).
        let mut tasks = Vec::new();
        for i in 0..8 {
            let path = path.clone();
            tasks.push(tokio::spawn(async move {
                let s = Store::open(&path).await.unwrap();
                let owner = Owner { id: format!("claimer-{i}"), pid: 1, host: "test".into() };
                let mut got = Vec::new();
                while let Some(j) = s.claim_next(sweep, &owner).await.unwrap() {
                    got.push((j.hash, j.attempt));
                    tokio::task::yield_now().await;
                }
                s.close().await;
                got
            }));
        }
        let mut all = Vec::new();
        let mut claimers_with_work = 0;
        for t in tasks {
            let got = t.await.unwrap();
            claimers_with_work += usize::from(!got.is_empty());
            all.extend(got);
        }
        assert_eq!(all.len(), jobs.len(), "every job claimed exactly once in total");
        let unique: HashSet<_> = all.iter().map(|(h, _)| h.clone()).collect();
        assert_eq!(unique.len(), jobs.len(), "no job claimed twice");
        assert!(all.iter().all(|(_, attempt)| *attempt == 1));
        assert!(claimers_with_work >= 2, "the claimers really competed");
        let st = store.status(sweep).await.unwrap();
        assert_eq!((st.running, st.pending), (jobs.len() as i64, 0));
    });
}

/// A job an interruption stopped is claimed again before the queue's next new job, even when the
/// queue was reordered behind it; a job that failed (retryable) waits for its turn.
#[test]
fn interrupted_jobs_are_claimed_before_new_ones() {
    let dir = tempfile::tempdir().unwrap();
    rt().block_on(async {
        let store = Store::create(&dir.path().join("o.sqlite")).await.unwrap();
        let owner = Owner::this_process();
        let jobs = [job(5, 25.0), job(10, 25.0), job(20, 25.0), job(30, 25.0)];
        let sweep = new_sweep(&store, "o", &jobs).await;
        let first = store.claim_next(sweep, &owner).await.unwrap().unwrap();
        let second = store.claim_next(sweep, &owner).await.unwrap().unwrap();
        assert_eq!((first.hash.as_str(), second.hash.as_str()), (jobs[0].hash.as_str(), jobs[1].hash.as_str()));
        // The first fails (charged to its budget), the second is interrupted.
        store.requeue_job(&first.hash, true, Some("exit 1")).await.unwrap();
        store.requeue_job(&second.hash, false, None).await.unwrap();
        // The queue reordered: the interrupted job now last.
        let reordered: Vec<NewJob> = jobs.iter().enumerate().map(|(i, j)| NewJob { position: if i == 1 { 99 } else { i as i64 }, ..j.clone() }).collect();
        new_sweep(&store, "o", &reordered).await;
        let order: Vec<(String, i64)> = {
            let mut v = Vec::new();
            while let Some(c) = store.claim_next(sweep, &owner).await.unwrap() {
                v.push((c.hash, c.attempt));
            }
            v
        };
        let want = [(&jobs[1], 2), (&jobs[0], 2), (&jobs[2], 1), (&jobs[3], 1)];
        assert_eq!(order, want.iter().map(|(j, a)| (j.hash.clone(), *a)).collect::<Vec<_>>());
    });
}

#[test]
fn ingestion_is_idempotent() {
    let dir = tempfile::tempdir().unwrap();
    rt().block_on(async {
        let store = Store::create(&dir.path().join("i.sqlite")).await.unwrap();
        let j = job(5, 25.0);
        let sweep = new_sweep(&store, "i", std::slice::from_ref(&j)).await;
        let owner = Owner::this_process();
        let c = store.claim_next(sweep, &owner).await.unwrap().unwrap();
        store.begin_attempt(&c.hash, c.attempt, &owner, "local", false).await.unwrap();
        store.complete_job(&c.hash, c.attempt, Outcome::Done, Some(0), &obs(1e-15), "{\"a\":1}").await.unwrap();
        // A second ingestion of the same job (e.g. after a crash between ingest and exit) must
        // not change what is stored.
        store.complete_job(&c.hash, c.attempt, Outcome::Done, Some(0), &obs(9e-15), "{\"a\":2}").await.unwrap();
        let (n, ingestions, volume, text): (i64, i64, f64, String) =
            sqlx::query_as("SELECT COUNT(*), MAX(ingestions), MAX(volume_m3), MAX(result_json) FROM results")
                .fetch_one(store.pool())
                .await
                .unwrap();
        assert_eq!((n, ingestions, volume, text.as_str()), (1, 2, 1e-15, "{\"a\":1}"));
        let st = store.status(sweep).await.unwrap();
        assert_eq!((st.total, st.done, st.attempts), (1, 1, 1));
    });
}

#[test]
fn a_done_job_is_done_for_every_sweep_that_contains_it() {
    let dir = tempfile::tempdir().unwrap();
    rt().block_on(async {
        let store = Store::create(&dir.path().join("s.sqlite")).await.unwrap();
        let owner = Owner::this_process();
        let a = new_sweep(&store, "a", &[job(5, 25.0), job(10, 25.0)]).await;
        while let Some(c) = store.claim_next(a, &owner).await.unwrap() {
            store.begin_attempt(&c.hash, c.attempt, &owner, "local", false).await.unwrap();
            store.complete_job(&c.hash, c.attempt, Outcome::Done, Some(0), &obs(1e-15), "{}").await.unwrap();
        }
        let b = new_sweep(&store, "b", &[job(10, 25.0), job(20, 25.0)]).await;
        let st = store.status(b).await.unwrap();
        assert_eq!((st.total, st.done, st.pending), (2, 1, 1));
        let c = store.claim_next(b, &owner).await.unwrap().unwrap();
        assert_eq!(c.hash, job(20, 25.0).hash, "only the new job is claimable");
        assert!(store.claim_next(b, &owner).await.unwrap().is_none());
        // Re-registering a sweep replaces its membership but keeps the jobs and their state.
        let a2 = new_sweep(&store, "a", &[job(5, 25.0)]).await;
        assert_eq!(a2, a);
        let st = store.status(a).await.unwrap();
        assert_eq!((st.total, st.done), (1, 1));
    });
}

#[test]
fn files_that_are_not_sweep_databases_are_refused_and_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    rt().block_on(async {
        let garbage = dir.path().join("garbage.sqlite");
        std::fs::write(&garbage, b"this is not a database, just text that is long enough").unwrap();
        let before = std::fs::read(&garbage).unwrap();
        for open in [true, false] {
            let err = if open { Store::open(&garbage).await.unwrap_err() } else { Store::create(&garbage).await.unwrap_err() };
            assert!(matches!(err, orchestrator::store::StoreError::Input(_)), "{err}");
        }
        assert_eq!(std::fs::read(&garbage).unwrap(), before);

        let missing = dir.path().join("missing.sqlite");
        assert!(Store::open(&missing).await.unwrap_err().to_string().contains("no sweep database"));
        assert!(!missing.exists(), "opening never creates");

        // A real SQLite database of someone else.
        let other = dir.path().join("other.sqlite");
        {
            let s = Store::create(&dir.path().join("tmp.sqlite")).await.unwrap();
            s.close().await;
            let opts = sqlx::sqlite::SqliteConnectOptions::new().filename(&other).create_if_missing(true);
            let pool = sqlx::SqlitePool::connect_with(opts).await.unwrap();
            sqlx::query("CREATE TABLE photos (id INTEGER)").execute(&pool).await.unwrap();
            pool.close().await;
        }
        let err = Store::open(&other).await.unwrap_err();
        assert!(err.to_string().contains("not a sweep database"), "{err}");
        let err = Store::create(&other).await.unwrap_err();
        assert!(err.to_string().contains("not a sweep database"), "{err}");
    });
}

/// Rows are read with the frame rule of `orchestrator::frame` applied (the yield of the fixed
/// frame, a box-limited crater flagged), while the stored columns stay the engine's: every
/// reader of rows — results CSV, fits, report, plots — sees the same values.
#[test]
fn rows_are_read_in_the_frames_of_the_frame_rule() {
    let dir = tempfile::tempdir().unwrap();
    rt().block_on(async {
        let store = Store::create(&dir.path().join("f.sqlite")).await.unwrap();
        let jobs = [job(500, 150.0), job(50, 25.0)];
        let sweep = new_sweep(&store, "f", &jobs).await;
        let owner = Owner::this_process();
        // (lab depth µm, lab yield), in claim (grid) order: N_p = 50's crater floor is far above
        // the slab's lower face at 10 µm; N_p = 500's, 70 − 62 µm, below it.
        for (lab_depth_um, lab_yield) in [(12.0, 51), (62.0, 774)] {
            let c = store.claim_next(sweep, &owner).await.unwrap().unwrap();
            store.begin_attempt(&c.hash, c.attempt, &owner, "local", false).await.unwrap();
            let result = serde_json::json!({
                "ejecta": {"yield": 900, "from_projectile": 1},
                "analysis": {"surface": {"surface_z_m": 70e-6}, "crater": {"slab_z_m": [10e-6, 75e-6]},
                             "frames": {"measured_in": "bed", "other": {"frame": "lab", "depth_m": lab_depth_um * 1e-6, "volume_m3": 2e-15, "yield": lab_yield}}}
            });
            let o = Observables { ejecta_yield: 900.0, from_projectile: Some(1.0), ..obs(1e-15) };
            store.complete_job(&c.hash, c.attempt, Outcome::Done, Some(0), &o, &result.to_string()).await.unwrap();
        }
        let rows = store.rows(sweep).await.unwrap();
        let got: Vec<(i64, Option<f64>, Option<f64>, bool, Option<f64>)> =
            rows.iter().map(|r| (r.np, r.ejecta_yield, r.from_target, r.box_limited, r.volume_m3)).collect();
        assert_eq!(got, vec![(50, Some(51.0), Some(50.0), false, Some(1e-15)), (500, Some(774.0), Some(773.0), true, Some(2e-15))]);
        assert!(!rows[1].crater_resolved() && rows[0].crater_resolved());
        let stored: Vec<(f64,)> = sqlx::query_as("SELECT ejecta_yield FROM results ORDER BY ejecta_yield").fetch_all(store.pool()).await.unwrap();
        assert_eq!(stored, vec![(900.0,), (900.0,)], "the stored columns are the engine's");
    });
}
