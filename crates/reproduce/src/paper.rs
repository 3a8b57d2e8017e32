//! The paper's printed values, typed in from the paper (Vázquez et al., SEAMS 2025) (never
//! read at run time), each with the table and row it comes from.

/// Where a value is printed in the paper.
pub const RQ1_TABLE: &str = "Table \"Hybrid approach compared to a full-MDP model\" (table:fullMDP)";
pub const RQ3_TABLE: &str = "Table \"Computational times and model sizes for RQ3\" (table:RQ2)";

/// A mean and its standard deviation, as printed.
#[derive(Debug, Clone, Copy)]
pub struct MeanSd {
    pub mean: f64,
    pub sd: f64,
}

const fn ms(mean: f64, sd: f64) -> MeanSd {
    MeanSd { mean, sd }
}

/// One row of the RQ1 table.
#[derive(Debug, Clone, Copy)]
pub struct Rq1Row {
    pub id: &'static str,
    /// |T|, |L|, retries, agents as printed.
    pub tasks: u32,
    pub locations: u32,
    pub retries: &'static str,
    pub agents: &'static str,
    /// Full MDP verification approach: states, transitions, PRISM time (s), |PS|, as printed (text:
    /// "OOM", "Timeout", "-").
    pub mdp_states: &'static str,
    pub mdp_transitions: &'static str,
    pub mdp_seconds: &'static str,
    pub mdp_ps: &'static str,
    /// Hybrid approach: the DTMC at maximum bounds, planner time (s), verification and search time (s),
    /// |PS| mean (SD).
    pub dtmc_states: u64,
    pub dtmc_transitions: u64,
    pub planner: MeanSd,
    pub search: MeanSd,
    pub ps: MeanSd,
}

pub const RQ1: [Rq1Row; 4] = [
    Rq1Row {
        id: "M1",
        tasks: 3,
        locations: 9,
        retries: "1",
        agents: "1 human, 1 robot",
        mdp_states: "35,081",
        mdp_transitions: "172,714",
        mdp_seconds: "196.69 (85.38)",
        mdp_ps: "3",
        dtmc_states: 14,
        dtmc_transitions: 17,
        planner: ms(0.29, 0.02),
        search: ms(104.2, 1.85),
        ps: ms(1.0, 0.0),
    },
    Rq1Row {
        id: "M2",
        tasks: 2,
        locations: 6,
        retries: "3",
        agents: "1 human, 1 robot",
        mdp_states: "134,581",
        mdp_transitions: "541,767",
        mdp_seconds: "128.53 (53.93)",
        mdp_ps: "3",
        dtmc_states: 36,
        dtmc_transitions: 48,
        planner: ms(0.33, 0.02),
        search: ms(105.7, 5.94),
        ps: ms(4.0, 0.0),
    },
    Rq1Row {
        id: "M3",
        tasks: 3,
        locations: 9,
        retries: "CS",
        agents: "2 human, 2 robot",
        mdp_states: "270,100,547",
        mdp_transitions: "1,351,524,022",
        mdp_seconds: "Timeout",
        mdp_ps: "-",
        dtmc_states: 398,
        dtmc_transitions: 553,
        planner: ms(0.33, 0.02),
        search: ms(884.2, 138.06),
        ps: ms(47.80, 7.87),
    },
    Rq1Row {
        id: "M4",
        tasks: 10,
        locations: 9,
        retries: "CS",
        agents: "2 human, 2 robot",
        mdp_states: "OOM",
        mdp_transitions: "OOM",
        mdp_seconds: "-",
        mdp_ps: "-",
        dtmc_states: 1_825_976,
        dtmc_transitions: 3_822_145,
        planner: ms(2.02, 0.08),
        search: ms(128.1, 10.31),
        ps: ms(39.93, 3.17),
    },
];

/// RQ1 text (Results, RQ1): M3's front points and verified plans on average.
pub const RQ1_M3_FRONT_POINTS: f64 = 8.51;
pub const RQ1_M3_PLANS: f64 = 27.77;

/// The bounded cumulative reward of the paper's full-MDP property, R_min=?[C<=20] (Results, RQ1).
pub const RQ1_COST_BOUND: u32 = 20;

/// The EvoChecker budget (Implementation details): population 30, 150 evaluations; 100 in RQ3.
pub const POPULATION: usize = 30;
pub const EVALUATIONS: usize = 150;
pub const RQ3_POPULATION: usize = 100;
/// Runs per configuration in RQ1 (Experimental setup: "over 30 runs") and missions per RQ3 row.
pub const RUNS: usize = 30;

/// The authors' published logs (their artifact's timings, read once by hand; means of 30 runs):
/// EvoChecker seconds per run of each log file, and the row each file belongs to by the reference's
/// README (config3 holds the 10-task vineyard runs, config4 the 3-task M3 runs). The printed search
/// column is 60 times these means (104.2, 105.7, 884.2, 128.1), with M3 and M4 the other way round.
pub const LOGGED_SEARCH_SECONDS: [(&str, f64, &str); 4] = [
    ("M1", 1.737, "evochecker-config2.txt"),
    ("M2", 1.762, "evochecker-config1.txt"),
    ("M3", 2.136, "evochecker-config4.txt"),
    ("M4", 14.737, "evochecker-config3.txt"),
];
/// Their planner logs (planner-problemN.txt): M1 0.333 s and M2 0.298 s, printed as 0.29 and 0.33.
pub const LOGGED_PLANNER_SECONDS: [(&str, f64); 4] = [("M1", 0.333), ("M2", 0.298), ("M3", 0.331), ("M4", 2.028)];

/// One row of the RQ3 table: numerical planner time (s), verification and search time (s), states and
/// transitions, each with its SD, in the units the header gives (folded into the values here).
#[derive(Debug, Clone, Copy)]
pub struct Rq3Row {
    pub tasks: usize,
    pub agents: usize,
    pub planner: MeanSd,
    pub search_seconds: MeanSd,
    pub states: MeanSd,
    pub transitions: MeanSd,
    /// The cells as printed, with the header's units.
    pub printed: [&'static str; 4],
}

/// The upper block: 10-13 tasks, 4 agents ("Verif. & search time (SD x 10^4) [s]", "# states x 10^7
/// (SD x 10^9)", "# transitions x 10^9 (SD x 10^10)"); geometric median and SD (Experimental setup).
pub const RQ3_TASKS: [Rq3Row; 4] = [
    Rq3Row {
        tasks: 10,
        agents: 4,
        planner: ms(3.71, 11.85),
        search_seconds: ms(4_760.4, 0.06e4),
        states: ms(1.89e7, 0.43e9),
        transitions: ms(0.06e9, 0.15e10),
        printed: ["3.71 (11.85)", "4,760.4 (0.06 x 10^4)", "1.89 x 10^7 (0.43 x 10^9)", "0.06 x 10^9 (0.15 x 10^10)"],
    },
    Rq3Row {
        tasks: 11,
        agents: 4,
        planner: ms(14.11, 10.35),
        search_seconds: ms(21_301.05, 16.2e4),
        states: ms(18.64e7, 20.00e9),
        transitions: ms(0.55e9, 5.17e10),
        printed: [
            "14.11 (10.35)",
            "21,301.05 (16.2 x 10^4)",
            "18.64 x 10^7 (20.00 x 10^9)",
            "0.55 x 10^9 (5.17 x 10^10)",
        ],
    },
    Rq3Row {
        tasks: 12,
        agents: 4,
        planner: ms(16.02, 35.12),
        search_seconds: ms(73_001.82, 28.2e4),
        states: ms(84.39e7, 547.00e9),
        transitions: ms(2.62e9, 155.00e10),
        printed: [
            "16.02 (35.12)",
            "73,001.82 (28.2 x 10^4)",
            "84.39 x 10^7 (547.00 x 10^9)",
            "2.62 x 10^9 (155.00 x 10^10)",
        ],
    },
    Rq3Row {
        tasks: 13,
        agents: 4,
        planner: ms(32.43, 49.70),
        search_seconds: ms(348_623.4, 28.8e4),
        states: ms(684.40e7, 1034.00e9),
        transitions: ms(24.09e9, 382.0e10),
        printed: [
            "32.43 (49.70)",
            "348,623.4 (28.8 x 10^4)",
            "684.40 x 10^7 (1034.00 x 10^9)",
            "24.09 x 10^9 (382.0 x 10^10)",
        ],
    },
];

/// The lower block: the vineyard's 10 tasks with 2, 4 and 6 agents, one mission each ("all agents
/// starting from l1 resulted in a single plan per robot count"); verification and search in minutes;
/// one model size per row (no SD).
pub const RQ3_AGENTS: [Rq3Row; 3] = [
    agent_row(
        2,
        ms(0.53, 0.04),
        ms(7.54, 11.65),
        (1_872_856, 3_915_885),
        ["0.53 (0.04)", "7.54 (11.65) min", "1,872,856", "3,915,885"],
    ),
    agent_row(
        4,
        ms(2.10, 0.09),
        ms(13.92, 2.38),
        (1_825_976, 3_822_145),
        ["2.10 (0.09)", "13.92 (2.38) min", "1,825,976", "3,822,145"],
    ),
    agent_row(
        6,
        ms(9.39, 0.19),
        ms(15.31, 1.38),
        (1_872_856, 3_915_885),
        ["9.39 (0.19)", "15.31 (1.38) min", "1,872,856", "3,915,885"],
    ),
];

const fn agent_row(
    agents: usize,
    planner: MeanSd,
    minutes: MeanSd,
    size: (u64, u64),
    printed: [&'static str; 4],
) -> Rq3Row {
    Rq3Row {
        tasks: 10,
        agents,
        planner,
        search_seconds: ms(minutes.mean * 60.0, minutes.sd * 60.0),
        states: ms(size.0 as f64, 0.0),
        transitions: ms(size.1 as f64, 0.0),
        printed,
    }
}

/// RQ2 (Results, RQ2): the decision at each event of the scenario.
pub const RQ2_DECISIONS: [&str; 5] = [
    "N/A (a retry is anticipated)",
    "A1 (Plan B: more retries of t1l4)",
    "N/A (all plans meet 0.8)",
    "A2 (re-synthesis from S3)",
    "A3 (re-plan from S0)",
];
/// The paper's times of the C4 and C3 events (Results, RQ2: "At time 11", "At time 13").
pub const RQ2_C4_C3_TIMES: (u32, u32) = (11, 13);
/// Its summary of the scenario (Results, RQ2): "the execution of the hybrid planning was only required
/// at time 12", which contradicts its case A3 at time 13.
pub const RQ2_A3_SUMMARY_TIME: u32 = 12;
/// The scenario's values (Results, RQ2): C4 sets PSuccess(w2, t3l9) to 0.89, C3 sets gamma' = 0.9.
pub const RQ2_C4_PROBABILITY: f64 = 0.89;
pub const RQ2_C3_GAMMA: f64 = 0.9;
