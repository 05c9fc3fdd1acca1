//! The partitioner trait, its shared configuration and the name → constructor registry used
//! by the CLI and the experiment runner. A new partitioner is one file plus one line in
//! [`Registry::with_builtins`].

use crate::layout::{HitpointSite, WorkgroupLayout};
use crate::*;

/// Turns hitpoint sites into a [`WorkgroupLayout`].
pub trait Partitioner: Send + Sync {
    /// Registry name, e.g. `"hilbert"`.
    fn name(&self) -> &str;
    /// The partitioner's parameters, for stats.json.
    fn params(&self) -> serde_json::Value;
    /// Computes the layout; it always passes [`WorkgroupLayout::validate`].
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError>;
}

/// Settings shared by all registry constructors (each uses the ones it needs).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PartitionerConfig {
    /// Workgroup size W (a power of two).
    pub workgroup: usize,
    /// Random seed (k-means, evolutionary).
    pub seed: u64,
    /// Grid division factor n (evolutionary fitness).
    pub grid_divisions: u32,
    /// Wall-clock budget in seconds (evolutionary).
    pub time_budget_s: Option<f64>,
    /// Generation budget (evolutionary).
    pub generations: Option<usize>,
}

impl Default for PartitionerConfig {
    /// W = 64, seed 0, n = 32, no budgets (the evolutionary default of 100 generations applies).
    fn default() -> Self {
        PartitionerConfig {
            workgroup: 64,
            seed: 0,
            grid_divisions: 32,
            time_budget_s: None,
            generations: None,
        }
    }
}

/// Constructor stored in the registry.
pub type Constructor = fn(&PartitionerConfig) -> Result<Box<dyn Partitioner>, PartitionError>;

struct Entry {
    name: String,
    description: String,
    ctor: Constructor,
}

/// Name → constructor map.
#[derive(Default)]
pub struct Registry {
    entries: Vec<Entry>,
}

fn boxed<P: Partitioner + 'static>(
    p: Result<P, PartitionError>,
) -> Result<Box<dyn Partitioner>, PartitionError> {
    p.map(|p| Box::new(p) as Box<dyn Partitioner>)
}

fn evolutionary(
    c: &PartitionerConfig,
    strategy: SearchStrategy,
) -> Result<Box<dyn Partitioner>, PartitionError> {
    let mut p = EvolutionaryPartitioner::params(c.workgroup)
        .seed(c.seed)
        .grid_divisions(c.grid_divisions)
        .strategy(strategy);
    if let Some(g) = c.generations {
        p = p.generations(g);
    }
    if let Some(t) = c.time_budget_s {
        p = p.time_budget_s(t);
        if c.generations.is_none() {
            p = p.generations(usize::MAX);
        }
    }
    boxed(p.build())
}

impl Registry {
    /// A registry with the eight built-in partitioners.
    ///
    /// ```
    /// use ppmlab_clustering::{synthetic, PartitionerConfig, Registry};
    /// let reg = Registry::with_builtins();
    /// assert!(reg.names().contains(&"hilbert".to_string()));
    /// let cfg = PartitionerConfig { workgroup: 64, ..Default::default() };
    /// let sites = synthetic::cornell_hitpoints(32, 28, 2.0);
    /// for name in reg.names() {
    ///     let layout = reg.build(&name, &cfg)?.partition(&sites)?;
    ///     layout.validate(&sites)?;
    /// }
    /// // An unknown name lists the valid ones.
    /// let e = reg.build("kmean", &cfg).err().unwrap().to_string();
    /// assert!(e.contains("kmeans"));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn with_builtins() -> Self {
        let mut r = Registry::default();
        r.register(
            "object",
            "object order, pixel order inside an object (paper: hitpoint sorting)",
            |c| boxed(ObjectPartitioner::params(c.workgroup).build()),
        );
        r.register(
            "kmeans",
            "per-object k-means, clusters capped at W (the paper's method)",
            |c| boxed(KMeansPartitioner::params(c.workgroup).seed(c.seed).build()),
        );
        r.register(
            "balanced-kmeans",
            "size-constrained k-means, groups of exactly W",
            |c| boxed(BalancedKMeansPartitioner::params(c.workgroup).build()),
        );
        r.register("morton", "per-object Z-order cut into runs of W", |c| {
            boxed(CurvePartitioner::morton(c.workgroup).build())
        });
        r.register(
            "hilbert",
            "per-object 3-D Hilbert order cut into runs of W",
            |c| boxed(CurvePartitioner::hilbert(c.workgroup).build()),
        );
        r.register(
            "bisection",
            "recursive coordinate bisection into leaves of W",
            |c| boxed(BisectionPartitioner::params(c.workgroup).build()),
        );
        r.register(
            "bisection-packets",
            "bisection into leaves of W, each bisected again into grid-packet's packets of 16, 8 and 4 (bisection+packets)",
            |c| {
                let inner = BisectionPartitioner::params(c.workgroup).build()?;
                let name = "bisection-packets";
                Ok(Box::new(crate::packet::PacketOrder::new(Box::new(inner), name)))
            },
        );
        r.register(
            "evolutionary",
            "(4+8) population search over group assignments from the hilbert, bisection, morton layouts",
            |c| evolutionary(c, SearchStrategy::DEFAULT_POPULATION),
        );
        r.register(
            "evolutionary-climber",
            "(1+1) hill-climber over group assignments from the best of hilbert, bisection, morton",
            |c| evolutionary(c, SearchStrategy::OnePlusOne),
        );
        r
    }

    /// Adds (or replaces) a partitioner.
    pub fn register(&mut self, name: &str, description: &str, ctor: Constructor) {
        let e = Entry {
            name: name.to_string(),
            description: description.to_string(),
            ctor,
        };
        match self.entries.iter_mut().find(|x| x.name == name) {
            Some(x) => *x = e,
            None => self.entries.push(e),
        }
    }

    /// Builds the partitioner `name`; `NAME+packets` builds NAME with each workgroup reordered
    /// into grid-packet's packets ([`crate::packet::PacketOrder`]). An unknown name gives
    /// [`PartitionError::UnknownPartitioner`] listing the valid names.
    pub fn build(
        &self,
        name: &str,
        cfg: &PartitionerConfig,
    ) -> Result<Box<dyn Partitioner>, PartitionError> {
        if let Some(inner) = name.strip_suffix(crate::packet::PACKETS_SUFFIX) {
            let p = self.build(inner, cfg)?;
            return Ok(Box::new(crate::packet::PacketOrder::new(p, name)));
        }
        match self.entries.iter().find(|e| e.name == name) {
            Some(e) => (e.ctor)(cfg),
            None => Err(PartitionError::UnknownPartitioner {
                name: name.to_string(),
                valid: self.names(),
            }),
        }
    }

    /// True when [`Self::build`] knows `name`: a registered name, or one followed by
    /// [`crate::packet::PACKETS_SUFFIX`].
    pub fn knows(&self, name: &str) -> bool {
        let base = name
            .strip_suffix(crate::packet::PACKETS_SUFFIX)
            .unwrap_or(name);
        self.entries.iter().any(|e| e.name == base)
    }

    /// Registered names in registration order.
    pub fn names(&self) -> Vec<String> {
        self.entries.iter().map(|e| e.name.clone()).collect()
    }

    /// `(name, description)` pairs in registration order.
    pub fn descriptions(&self) -> Vec<(String, String)> {
        self.entries
            .iter()
            .map(|e| (e.name.clone(), e.description.clone()))
            .collect()
    }
}
