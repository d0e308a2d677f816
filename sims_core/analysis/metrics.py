"""The names of the evaluation metrics (thesis §4.8), light enough for the command line's parser."""

#: metrics that need reference annotations, and the tier each one reads
REFERENCE_METRICS = {"step_error": "Steps", "step_error_percent": "Steps",
                     "turn_error_deg": "Turns", "stability_deg": "Straights",
                     "straight_heading_error_deg": "Straights"}
#: metrics of the route alone
ROUTE_METRICS = ("loop_closure_percent", "loop_closure_error", "path_length")
#: metrics of the route against the distance really walked (distance.txt beside walk.dat)
DISTANCE_METRICS = ("path_length_error_percent",)
DISTANCE_FILE = "distance.txt"
METRICS = tuple(REFERENCE_METRICS) + ROUTE_METRICS + DISTANCE_METRICS
#: metrics that depend on the detected steps only (no heading needed)
STEP_METRICS = ("step_error", "step_error_percent")
