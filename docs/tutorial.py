# %% [markdown]
# # From a scene to a fitted roughness
#
# A sphere rests under a smooth plane; the vessel is inverted and the sphere falls away.
# How fast it leaves the plane depends on the gap δ0 its surface roughness keeps between
# them: the paper's eq. (3.1) reads δ0 off the times to fall one radius and one diameter.
# This script makes such an experiment synthetically (so the truth is known), tracks it
# like a recorded one, and estimates δ0 three ways. Run it as a script
# (`python docs/tutorial.py`) or cell by cell in a notebook; the tests run it
# (tests/test_docs.py).

# %%
import tempfile
from pathlib import Path

import sedtrack

work = Path(tempfile.mkdtemp(prefix="sedtrack-tutorial-"))

# %% [markdown]
# ## 1. The scene
#
# A scene file says everything about a synthetic experiment, in SI units (every key:
# docs/files.md). Here a teflon sphere of radius 3.18 mm with 10 µm bumps in glycerine,
# seen by one side camera at 5 frames per second.

# %%
SCENE = """
schema_version = 1
kind = "plane"
seed = 3
duration_s = 65.0

[fluid]
density_kg_m3 = 1112.0
temperature_C = 22.0
viscosity_Pa_s = 40.37

[heavy]
radius_m = 3.18e-3
density_kg_m3 = 2154.0
grey = 230
roughness = { small_m = 10e-6 }

[motion]                    # at rest 10 µm below the plane; the vessel turns at t = 2 s
gap0_m = 10e-6
inversion_s = 2.0
plane_z_m = 0.0
law = "exact"               # Brenner's (1961) exact normal mobility

[background]
grey = 25
plane_grey = 110

[cameras.side]
resolution = [128, 240]
frame_rate_hz = 5.0
scale_px_per_m = 12000.0
centre_m = [0.0, 0.0, -9.0e-3]
effects = [{ kind = "noise", sigma = 2.0 }]
"""
scene_file = work / "fall.toml"
scene_file.write_text(SCENE)

# %% [markdown]
# ## 2. Render it
#
# `simulate` writes an experiment folder as a lab's would look (`experiment.toml` and the
# video), plus the exact truth (`truth.csv`).

# %%
folder = sedtrack.simulate(scene_file, work / "fall")
print(sorted(p.name for p in folder.iterdir()))

# %% [markdown]
# ## 3. Track it
#
# The tracker reads only what a lab would have: the video and `experiment.toml`. It fits
# the sphere's rim in every frame to a fraction of a pixel.

# %%
tracked = sedtrack.track(folder)
print(tracked)
side = tracked.tracks[tracked.tracks.camera == "side"]
print(side[["t", "x_px", "y_px", "r_px"]].describe().loc[["mean", "std"]])

# %% [markdown]
# ## 4. Estimate the roughness
#
# Three estimators, each with its 1σ split into tracking noise and the uncertainty of the
# inversion instant: `paper` is eq. (3.1) itself (leading order in δ0/a; it reads exact
# falls high), `lubrication` and `exact` fit the whole track with the law behind (3.1)
# and with the exact mobility. δ0 in metres is δ0/a times the radius.

# %%
outcome = sedtrack.roughness(folder)
print(outcome)
radius_m = 3.18e-3
for method, e in outcome.estimates.items():
    print(f"{method:12s} δ0 = {e.value * radius_m * 1e6:6.2f} ± {e.sigma * radius_m * 1e6:.2f} µm")

# %% [markdown]
# The scene's δ0 is 10 µm: the exact whole-track fit recovers it within its interval;
# eq. (3.1) as printed reads it high, which is why the report shows it beside the exact
# one rather than as the answer.

# %%
exact = outcome.estimates["exact"]
assert abs(exact.value * radius_m - 10e-6) < 3 * exact.sigma * radius_m + 0.1e-6
