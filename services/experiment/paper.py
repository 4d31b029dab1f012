"""The paper's GCWorld figures (Korpan and Epstein, Tables 2 and 3 and section V), for the
column beside ours. Source: the LaTeX of the paper, `tab:resultssuccess` and `tab:resultstravel`."""

SOURCE = "Korpan & Epstein, Deliberate Exploration Supports Navigation in Unfamiliar Worlds, Tables 2-3"

# navigator -> figure -> value (percent for rates and coverage, seconds, metres)
PAPER_GCWORLD = {
    "semaforr-a": {"success_rate": 46.17, "coverage_initial": 0.00, "coverage_final": 22.97,
                   "travel_time_s": 8216.45, "distance_m": 5889.49},
    "semaforr": {"success_rate": 70.60, "coverage_initial": 12.65, "coverage_final": 27.94,
                 "travel_time_s": 5608.93, "distance_m": 4610.87,
                 "total_time_s": 6693.02, "total_distance_m": 5769.50, "exploration_time_s": 1084.10},
}
