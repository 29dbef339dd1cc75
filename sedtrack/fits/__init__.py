"""The model fits of the paper's figures 13–15 and the engine they share.

- :mod:`~sedtrack.fits.engine`: least-squares fits with intervals at a stated level,
  multistart, profile likelihood, AR(1) errors (lmfit);
- :mod:`~sedtrack.fits.trajectory`: figure 13 (Δŷ0 and ξ at θ = 90° from a trajectory);
- :mod:`~sedtrack.fits.rotations`: figure 14, fit (b) (β0, μf, ξL from the rotations);
- :mod:`~sedtrack.fits.separations`: figure 15, fit (c) (ξL, μf from ξ0 against θ, eq. 5.1);
- :mod:`~sedtrack.fits.settings`: the fit settings file (``fit.toml``);
- :mod:`~sedtrack.fits.contact_fits`: what fits (b) and (c) take from the tracked tables;
- :mod:`~sedtrack.fits.records`, :mod:`~sedtrack.fits.theta_bins`: outcomes as records,
  ξ binned by θ.
"""
