//! A campaign folder holds one campaign: one method (Table I's baseline rows another, the
//! baseline), one sensor preset, one world, one engine. A run of another campaign is refused at the door
//! — by the campaign, the merge and the report alike — so that no summary pools runs that
//! do not belong together.

use std::collections::{BTreeSet, HashMap};
use std::fmt;

use crate::campaign::Campaign;
use crate::protocol::{Experiment, MethodRole, settings};
use crate::records::RunRecord;

/// A name and the parameters hash behind it.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Named {
    pub name: String,
    pub hash: String,
}

impl fmt::Display for Named {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.name, self.hash)
    }
}

/// What makes a campaign the one it is. A folder whose runs are all Table I's baseline rows
/// has no chosen method yet, and one without them no baseline.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Identity {
    pub method: Option<Named>,
    pub baseline: Option<Named>,
    pub sensors: String,
    pub world: Named,
    pub engine: String,
}

impl fmt::Display for Identity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(method) = &self.method {
            write!(f, "method {method}, ")?;
        }
        if let Some(baseline) = &self.baseline {
            write!(f, "Table I's baseline rows by {baseline}, ")?;
        }
        write!(
            f,
            "sensors {}, world {}, engine {}",
            self.sensors, self.world, self.engine
        )
    }
}

/// Records of more than one campaign, the first two told apart.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("holds runs of two campaigns ({first}; and {second})")]
pub struct MixedRuns {
    pub first: String,
    pub second: String,
}

impl Identity {
    /// The campaign's own.
    pub fn of_campaign(campaign: &Campaign) -> Identity {
        let named = |m: &blindgrasp_method::Method| Named {
            name: m.name.clone(),
            hash: m.parameters_hash(),
        };
        let world = &campaign.simulation.world;
        Identity {
            method: Some(named(&campaign.method)),
            baseline: Some(named(&campaign.baseline)),
            sensors: campaign.sensors.name.clone(),
            world: Named {
                name: world.name.clone(),
                hash: world.parameters_hash(),
            },
            engine: campaign.simulation.config.engine.name().to_string(),
        }
    }

    /// The one campaign `records` belong to (`None` for no records), or the first two that
    /// differ.
    pub fn of_records<'r>(
        records: impl IntoIterator<Item = &'r RunRecord>,
    ) -> Result<Option<Identity>, MixedRuns> {
        let roles = Roles::default();
        let mut methods = [BTreeSet::new(), BTreeSet::new()];
        let mut sensors = BTreeSet::new();
        let mut worlds = BTreeSet::new();
        let mut engines = BTreeSet::new();
        for record in records {
            let named = Named {
                name: record.method.clone(),
                hash: record.method_hash.clone(),
            };
            methods[roles.is_baseline(record) as usize].insert(named);
            sensors.insert(record.sensors.clone());
            worlds.insert(Named {
                name: record.world.clone(),
                hash: record.world_hash.clone(),
            });
            engines.insert(record.engine.clone());
        }
        let [chosen, baseline] = methods;
        let mixed = |what: &str, values: Vec<String>| MixedRuns {
            first: format!("{what} {}", values[0]),
            second: format!("{what} {}", values[1]),
        };
        let shown = |set: &BTreeSet<Named>| set.iter().map(Named::to_string).collect::<Vec<_>>();
        for (what, set) in [("method", &chosen), ("Table I's baseline", &baseline)] {
            if set.len() > 1 {
                return Err(mixed(what, shown(set)));
            }
        }
        if sensors.len() > 1 {
            return Err(mixed("sensors", sensors.into_iter().collect()));
        }
        if worlds.len() > 1 {
            return Err(mixed("world", shown(&worlds)));
        }
        if engines.len() > 1 {
            return Err(mixed("engine", engines.into_iter().collect()));
        }
        let (Some(sensors), Some(world), Some(engine)) =
            (sensors.pop_first(), worlds.pop_first(), engines.pop_first())
        else {
            return Ok(None);
        };
        Ok(Some(Identity {
            method: chosen.into_iter().next(),
            baseline: baseline.into_iter().next(),
            sensors,
            world,
            engine,
        }))
    }

    /// Whether runs of `self` and of `other` may share a folder: every part both have equal.
    pub fn agrees_with(&self, other: &Identity) -> bool {
        let same = |a: &Option<Named>, b: &Option<Named>| match (a, b) {
            (Some(a), Some(b)) => a == b,
            _ => true,
        };
        same(&self.method, &other.method)
            && same(&self.baseline, &other.baseline)
            && self.sensors == other.sensors
            && self.world == other.world
            && self.engine == other.engine
    }
}

/// Which settings run Table I's baseline, from the protocol.
struct Roles {
    baseline_settings: HashMap<(String, String), bool>,
}

impl Default for Roles {
    fn default() -> Self {
        let baseline_settings = Experiment::ALL
            .iter()
            .flat_map(|&experiment| settings(experiment))
            .map(|s| {
                let key = (s.experiment.name().to_string(), s.id.clone());
                (key, s.method == MethodRole::Baseline)
            })
            .collect();
        Roles { baseline_settings }
    }
}

impl Roles {
    fn is_baseline(&self, record: &RunRecord) -> bool {
        let key = (record.experiment.clone(), record.setting.clone());
        self.baseline_settings.get(&key).copied().unwrap_or(false)
    }
}
