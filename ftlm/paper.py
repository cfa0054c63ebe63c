"""The numbers the paper reports, to put beside ours.

Source: ../shared/notes/controller-notes.md, "What the paper claims", which
reads them off the paper's Section 4.2 text and Table 2. Lists are
[link/joint 1, link/joint 2] in degrees; ``None`` where the paper gives no
number for that metric.
"""

# Section 4.2 (simulation), read from the text.
SIMULATION = {
    "psf": {
        "tracking_error_max_deg": [2.6, 1.7],
        "tracking_error_steady_state_deg": [0.2, 0.2],  # "approximately 0.2 deg for both links"
        "vibration_max_deg": [3.28, 0.47],
    },
    "fixed_time": {
        "tracking_error_max_deg": [2.1, 0.7],
        "tracking_error_steady_state_deg": [0.0, 0.0],  # "approach zero"
        "vibration_max_deg": [3.04, 0.44],
    },
}

# Vibrations under the fixed-time law "approach zero at approximately 11.4 s
# and 13.4 s" (instants, not durations after a transition).
SIMULATION_VIBRATION_ZERO_AT_S = [11.4, 13.4]

# Table 2 (experiment). Its "vibration peak-peak value" is "the peak-to-peak value of
# steady-state vibration" (Section 5.3 text): metrics' vibration_steady_state_peak_to_peak.
EXPERIMENT = {
    "psf": {
        "tracking_error_peak_to_peak_deg": [17.35, 3.84],
        "tracking_error_max_deg": [12.05, 1.51],
        "tracking_error_steady_state_deg": [0.42, 0.39],
        "vibration_steady_state_peak_to_peak_deg": [1.01, 0.77],
        "vibration_steady_state_deg": [0.63, 0.43],
    },
    "fixed_time": {
        "tracking_error_peak_to_peak_deg": [16.96, 2.85],
        "tracking_error_max_deg": [11.56, 0.71],
        "tracking_error_steady_state_deg": [0.16, 0.12],
        "vibration_steady_state_peak_to_peak_deg": [0.34, 0.33],
        "vibration_steady_state_deg": [0.32, 0.29],
    },
}
