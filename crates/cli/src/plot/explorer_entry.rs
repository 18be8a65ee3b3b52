//! The `--explorers` entries of `plot explore`: `NAME[/GLOBAL][:REPLAN]` (the syntax is in
//! `plot explore --help`).

use anyhow::{Result, anyhow};
use fnav_agents::default_asset;
use fnav_mapping::{ExplorerKind, Replan};

use fnav_agents::explore::GlobalKind;

/// One parsed `--explorers` entry.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Entry {
    /// `explore --explorer` name.
    pub(super) name: String,
    /// hierarchical's `--global` (a path or `nearest-frontier`) and its kind; `None` for the
    /// default.
    pub(super) global: Option<(String, GlobalKind)>,
    /// The GLOBAL part as written (for the label).
    pub(super) global_name: Option<String>,
    /// REPLAN override.
    pub(super) replan: Option<Replan>,
}

/// The global policies `learned-frontier/GLOBAL` and `hierarchical/GLOBAL` name: (name, asset
/// files, several being an ensemble, or none for the classical proposer, kind).
/// learned-frontier takes the frontier-selection ones only.
const GLOBALS: [(&str, &[&str], GlobalKind); 6] = [
    (
        "frontier",
        &["frontier_policy.safetensors"],
        GlobalKind::Frontier,
    ),
    ("any", &["frontier_any.safetensors"], GlobalKind::Frontier),
    (
        "families",
        &[
            "frontier_any.safetensors",
            "frontier_small.safetensors",
            "frontier_mixed.safetensors",
        ],
        GlobalKind::Frontier,
    ),
    (
        "polar-sparse",
        &["global_sparse.safetensors"],
        GlobalKind::Polar,
    ),
    (
        "polar-dense",
        &["global_dense_agent.safetensors"],
        GlobalKind::Polar,
    ),
    ("nearest-frontier", &[], GlobalKind::Auto),
];

/// Parses one `--explorers` entry; errors quote it and say what is allowed.
pub(super) fn parse_entry(spec: &str) -> Result<Entry> {
    let bad = |m: String| anyhow!("--explorers {spec:?}: {m} (see `plot explore --help`)");
    let (rest, replan) = match spec.rsplit_once(':') {
        Some((n, "commit")) => (n, Some(Replan::Commit)),
        Some((n, "on-change")) => (n, Some(Replan::OnChange)),
        Some((_, r)) => return Err(bad(format!("replan {r:?} is not commit or on-change"))),
        None => (spec, None),
    };
    let (name, global) = match rest.split_once('/') {
        Some((n, g)) => (n, Some(g)),
        None => (rest, None),
    };
    let learned = matches!(name, "learned-frontier" | "hierarchical");
    if !learned {
        ExplorerKind::from_name(name).map_err(|_| {
            bad(format!(
                "explorer {name:?} is unknown: known are {}, learned-frontier, hierarchical",
                ExplorerKind::ALL.map(ExplorerKind::name).join(", ")
            ))
        })?;
    }
    let resolved = match global {
        None => None,
        Some(g) if !learned => {
            return Err(bad(format!(
                "/{g}: only learned-frontier and hierarchical take a global policy"
            )));
        }
        Some(g) => {
            let Some(&(_, files, kind)) = GLOBALS.iter().find(|(n, ..)| *n == g) else {
                return Err(bad(format!(
                    "global policy {g:?} is unknown: known are {}",
                    GLOBALS.map(|(n, ..)| n).join(", ")
                )));
            };
            if name == "learned-frontier" && kind != GlobalKind::Frontier {
                return Err(bad(format!(
                    "/{g}: learned-frontier takes a frontier-selection policy (frontier, any, \
                     families)"
                )));
            }
            let path = if files.is_empty() {
                "nearest-frontier".to_string()
            } else {
                files
                    .iter()
                    .map(|f| default_asset(f).display().to_string())
                    .collect::<Vec<_>>()
                    .join("+")
            };
            Some((path, kind))
        }
    };
    Ok(Entry {
        name: name.to_string(),
        global: resolved,
        global_name: global.map(str::to_string),
        replan,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_parse_and_bad_ones_name_the_problem() {
        let e = parse_entry("hierarchical/polar-dense:commit").unwrap();
        assert_eq!(
            (e.name.as_str(), e.global_name.as_deref(), e.replan),
            ("hierarchical", Some("polar-dense"), Some(Replan::Commit))
        );
        let (path, kind) = e.global.unwrap();
        assert!(path.ends_with("global_dense_agent.safetensors") && kind == GlobalKind::Polar);
        let e = parse_entry("nearest-frontier:on-change").unwrap();
        assert_eq!((e.global, e.replan), (None, Some(Replan::OnChange)));
        let e = parse_entry("hierarchical/nearest-frontier").unwrap();
        assert_eq!(e.global.unwrap().0, "nearest-frontier");
        let e = parse_entry("learned-frontier/families").unwrap();
        let (path, kind) = e.global.unwrap();
        let members: Vec<&str> = path.split('+').collect();
        assert_eq!(members.len(), 3, "{path}");
        assert!(members[2].ends_with("frontier_mixed.safetensors") && kind == GlobalKind::Frontier);
        for (spec, want) in [
            ("nearest-frontie", "unknown"),
            ("utility:sometimes", "commit or on-change"),
            ("utility/any", "only learned-frontier and hierarchical"),
            ("learned-frontier/polar-sparse", "frontier-selection policy"),
            (
                "learned-frontier/nearest-frontier",
                "frontier-selection policy",
            ),
            (
                "hierarchical/polar",
                "known are frontier, any, families, polar-sparse",
            ),
        ] {
            let m = format!("{:#}", parse_entry(spec).unwrap_err());
            assert!(m.contains(spec) && m.contains(want), "{spec}: {m}");
        }
    }
}
