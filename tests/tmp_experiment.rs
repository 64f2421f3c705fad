use airdrop_mc::surrogate::{
    data::load_campaign,
    model::{evaluate, train_models},
};
#[test]
fn experiment() {
    let dir = std::path::Path::new("/tmp/sgt/camp");
    for (h, lr, pat) in [
        (vec![32usize, 32], 0.01, 200usize),
        (vec![32, 32], 0.01, 500),
        (vec![64, 64], 0.01, 200),
        (vec![64, 64], 0.003, 300),
        (vec![64, 64], 0.01, 500),
    ] {
        let mut ds = load_campaign(dir, None).unwrap();
        ds.spec.hidden_layers = h.clone();
        ds.spec.learning_rate = lr;
        ds.spec.patience_epochs = pat;
        ds.spec.max_epochs = 6000;
        let t = std::time::Instant::now();
        let m = train_models(&ds).unwrap();
        let e = evaluate(&m, &ds).unwrap();
        println!("{h:?} lr {lr} pat {pat}: {:.2}s reco ep {}/{} acc {:.3} seq {:.3} | surr ep {}/{} frechet train {:.2} val {:.2} test {:.2} pw {:.2} seqacc {:.3}",
          t.elapsed().as_secs_f64(), m.recogniser_k.training.best_epoch, m.recogniser_k.training.epochs_run, e.test.recogniser_k_accuracy, e.test.recogniser_sequence_accuracy,
          m.surrogate_pitch.training.best_epoch, m.surrogate_pitch.training.epochs_run, e.train.frechet_median_deg, e.validation.frechet_median_deg, e.test.frechet_median_deg, e.test.pointwise_max_error_median_deg, e.test.status_sequence_accuracy);
    }
}
