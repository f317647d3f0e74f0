#!/usr/bin/env python3
"""Writes scenarios/wind/great_belt_basis.json: the 2-mode basis of the Great Belt benchmark section
(IABSE TG3.1; docs/wind.md, Conventions) on a simply supported span L = 1624 m, with exact sine shapes,
mass-normalised: heave w = sqrt(2/(m L)) sin(pi x/L) (m = 22 740 kg/m, f_h = 0.100 Hz) and torsion
theta = sqrt(2/(I L)) sin(pi x/L) (I = 2.47e6 kg m^2/m, f_alpha = 0.278 Hz), damping 0.3 %,
401 stations. tests/aero.rs checks the file against these formulas."""
import json, math, pathlib
L, m, I, n = 1624.0, 22740.0, 2.47e6, 401
x = [L * k / (n - 1) for k in range(n)]
s = [math.sin(math.pi * v / L) for v in x]
ah, aa = math.sqrt(2 / (m * L)), math.sqrt(2 / (I * L))
basis = {
    "units": "SI",
    "modes": [
        {"frequency_hz": 0.100, "damping_ratio": 0.003, "modal_mass": 1.0},
        {"frequency_hz": 0.278, "damping_ratio": 0.003, "modal_mass": 1.0},
    ],
    "deck": {
        "x": x,
        "vertical": [[ah * v for v in s], [0.0] * n],
        "torsion": [[0.0] * n, [aa * v for v in s]],
    },
    "deck_mass_per_length": m,
    "response_points": [{"name": "C", "span": "main", "x": L / 2}],
}
out = pathlib.Path(__file__).resolve().parent.parent / "scenarios" / "wind" / "great_belt_basis.json"
out.write_text(json.dumps(basis, indent=1) + "\n")
print("wrote", out)
