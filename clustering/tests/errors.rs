//! Bad parameters give typed errors.
use ppmlab_clustering::*;

#[test]
fn bad_workgroups() {
    for w in [0usize, 3, 48, 100] {
        let e = PartitionError::InvalidWorkgroup { value: w };
        assert_eq!(ObjectPartitioner::params(w).build().unwrap_err(), e);
        assert_eq!(KMeansPartitioner::params(w).build().unwrap_err(), e);
        assert_eq!(BalancedKMeansPartitioner::params(w).build().unwrap_err(), e);
        assert_eq!(CurvePartitioner::morton(w).build().unwrap_err(), e);
        assert_eq!(CurvePartitioner::hilbert(w).build().unwrap_err(), e);
        assert_eq!(BisectionPartitioner::params(w).build().unwrap_err(), e);
        assert_eq!(EvolutionaryPartitioner::params(w).build().unwrap_err(), e);
        let cfg = PartitionerConfig {
            workgroup: w,
            ..Default::default()
        };
        for name in Registry::with_builtins().names() {
            assert_eq!(
                Registry::with_builtins().build(&name, &cfg).err().unwrap(),
                e
            );
        }
    }
}

#[test]
fn bad_parameters() {
    let param = |e: PartitionError| match e {
        PartitionError::InvalidParameter { name, .. } => name,
        other => panic!("unexpected {other:?}"),
    };
    assert_eq!(
        param(
            KMeansPartitioner::params(64)
                .max_n_iterations(0)
                .build()
                .unwrap_err()
        ),
        "max_n_iterations"
    );
    assert_eq!(
        param(
            KMeansPartitioner::params(64)
                .clusters_per_block(0)
                .build()
                .unwrap_err()
        ),
        "clusters_per_block"
    );
    assert_eq!(
        param(
            KMeansPartitioner::params(64)
                .tolerance(-1.0)
                .build()
                .unwrap_err()
        ),
        "tolerance"
    );
    assert_eq!(
        param(CurvePartitioner::morton(64).bits(22).build().unwrap_err()),
        "bits"
    );
    assert_eq!(
        param(CurvePartitioner::hilbert(64).bits(0).build().unwrap_err()),
        "bits"
    );
    assert_eq!(
        param(
            EvolutionaryPartitioner::params(64)
                .generations(0)
                .build()
                .unwrap_err()
        ),
        "generations"
    );
    assert_eq!(
        param(
            EvolutionaryPartitioner::params(64)
                .time_budget_s(f64::NAN)
                .build()
                .unwrap_err()
        ),
        "time_budget_s"
    );
    assert_eq!(
        param(
            EvolutionaryPartitioner::params(64)
                .grid_divisions(0)
                .build()
                .unwrap_err()
        ),
        "grid_divisions"
    );
    assert_eq!(
        param(
            EvolutionaryPartitioner::params(64)
                .filler_weight(-2.0)
                .build()
                .unwrap_err()
        ),
        "filler_weight"
    );
}

#[test]
fn unknown_name_lists_valid_names() {
    let reg = Registry::with_builtins();
    let err = reg
        .build("k-medoids", &PartitionerConfig::default())
        .err()
        .unwrap();
    let msg = err.to_string();
    for n in [
        "object",
        "kmeans",
        "balanced-kmeans",
        "morton",
        "hilbert",
        "bisection",
        "bisection-packets",
        "evolutionary",
        "evolutionary-climber",
    ] {
        assert!(msg.contains(n), "{msg}");
    }
    assert!(
        matches!(err, PartitionError::UnknownPartitioner { ref valid, .. } if valid.len() == 9)
    );
    assert_eq!(reg.names().len(), 9);
}

#[test]
fn bad_sites() {
    let p = CurvePartitioner::hilbert(4).build().unwrap();
    assert_eq!(p.partition(&[]).unwrap_err(), PartitionError::EmptyInput);
    let nan = [HitpointSite {
        position: [f32::NAN, 0.0, 0.0],
        object: 0,
        radius: 1.0,
        normal: [0.0, 0.0, 1.0],
    }];
    assert!(matches!(
        p.partition(&nan),
        Err(PartitionError::InvalidSite { index: 0, .. })
    ));
    let neg = [HitpointSite {
        position: [0.0; 3],
        object: 0,
        radius: -1.0,
        normal: [0.0, 0.0, 1.0],
    }];
    assert!(matches!(
        p.partition(&neg),
        Err(PartitionError::InvalidSite { index: 0, .. })
    ));
}

#[test]
fn custom_registration() {
    let mut reg = Registry::with_builtins();
    reg.register("mine", "object order under another name", |c| {
        Ok(Box::new(ObjectPartitioner::params(c.workgroup).build()?))
    });
    assert!(reg.names().contains(&"mine".to_string()));
    assert_eq!(
        reg.build("mine", &PartitionerConfig::default())
            .unwrap()
            .name(),
        "object"
    );
}
