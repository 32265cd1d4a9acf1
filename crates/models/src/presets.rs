//! Named thesis scenarios: a model, a short description, and configuration overrides.
//!
//! A preset is applied first; a configuration file and `--set` overrides then change it. A
//! *study* preset runs several configurations (one per value of a swept key) and tabulates them;
//! its swept key may not be changed.

use crate::config::ConfigError;

/// A named scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preset {
    /// Name, as given to `--preset`.
    pub name: &'static str,
    /// The model it runs.
    pub model: &'static str,
    /// What it reproduces.
    pub description: &'static str,
    /// `key=value` overrides applied to the model's defaults.
    pub overrides: &'static [&'static str],
    /// For a study: one run per entry, each entry a list of further overrides.
    pub sweep: &'static [&'static [&'static str]],
    /// For a study: the keys it sweeps (each entry sets them to its own value), which a
    /// configuration file or `--set` may not change (see [`Preset::check_swept`]). Other keys
    /// that the entries set (the Table 3.1 `time.steps`) may be overridden for every run.
    pub swept: &'static [&'static str],
}

impl Preset {
    /// Checks that `doc` (the user's configuration, without the preset) sets none of the keys
    /// this study sweeps: it would give every run the same value.
    ///
    /// # Errors
    /// [`ConfigError::Swept`] naming the first such key and the preset.
    pub fn check_swept(&self, doc: &toml::Table) -> Result<(), ConfigError> {
        match self
            .swept
            .iter()
            .find(|k| crate::config::lookup(doc, k).is_some())
        {
            Some(key) => Err(ConfigError::Swept {
                key: (*key).to_string(),
                preset: self.name.to_string(),
            }),
            None => Ok(()),
        }
    }

    /// The overrides of sweep entry `entry` that set the swept keys (`time.tau=2e-2`): what
    /// tells its run from the others.
    pub fn swept_values(&self, entry: &[&'static str]) -> Vec<&'static str> {
        entry
            .iter()
            .copied()
            .filter(|o| {
                o.split_once('=')
                    .is_some_and(|(k, _)| self.swept.contains(&k.trim()))
            })
            .collect()
    }
}

/// All presets.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "schnakenberg-gamma29",
        model: "schnakenberg",
        description: "Figs 3.4, 3.5, 3.6a: gamma = 29, tau = 2e-3, t = 10 on the r = 5 disk (the defaults)",
        overrides: &["params.gamma=29", "time.tau=2e-3", "time.t_end=10"],
        sweep: &[],
        swept: &[],
    },
    Preset {
        name: "schnakenberg-gamma100",
        model: "schnakenberg",
        description: "Fig 3.6b: gamma = 100, tau = 2e-3, t = 10 on the r = 5 disk (still changing at t = 10, unlike the thesis' claim: see the README)",
        overrides: &["params.gamma=100", "time.tau=2e-3", "time.t_end=10"],
        sweep: &[],
        swept: &[],
    },
    Preset {
        name: "schnakenberg-table3.1",
        model: "schnakenberg",
        description: "Table 3.1: one run per tau in {2e-2, 1.85e-2, 1.82e-2, 1.33e-2, 1e-2, 2e-3, 1e-3} with the thesis' step counts (t ~ 10); \
                      prints steps, relative change (3.2.46), ||(u^{n+1}-u^n)/tau||_L2 and its nodal norm (the thesis' column) at t = 10",
        overrides: &["params.gamma=29", "output.every=0", "output.plot=false"],
        // The thesis' step counts (they set the end): N·τ is 10 to within 0.3 %.
        sweep: &[
            &["time.tau=2e-2", "time.steps=500"],
            &["time.tau=1.85e-2", "time.steps=540"],
            &["time.tau=1.82e-2", "time.steps=550"],
            &["time.tau=1.33e-2", "time.steps=750"],
            &["time.tau=1e-2", "time.steps=1000"],
            &["time.tau=2e-3", "time.steps=5000"],
            &["time.tau=1e-3", "time.steps=10000"],
        ],
        swept: &["time.tau"],
    },
    Preset {
        name: "biochemical-random",
        model: "biochemical",
        description: "Figs 3.10-3.13: rho_m and rho_a random about 1, tau = 2e-3, t = 6 on the r = 5 disk (the defaults)",
        overrides: &[
            "initial.kind=random",
            "initial.rho_m=1",
            "initial.rho_a=1",
            "time.tau=2e-3",
            "time.t_end=6",
        ],
        sweep: &[],
        swept: &[],
    },
    Preset {
        name: "biochemical-half-disk",
        model: "biochemical",
        description: "rho_a = 1 on the half x > 0 and 0 elsewhere, rho_m random about 1, tau = 2e-3, t = 6 on the r = 5 disk",
        overrides: &[
            "initial.kind=half_disk",
            "initial.rho_m=1",
            "initial.rho_a=1",
            "time.tau=2e-3",
            "time.t_end=6",
        ],
        sweep: &[],
        swept: &[],
    },
];

/// The preset called `name`.
pub fn find(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}
