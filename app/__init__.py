"""The SIMS window (Qt). Every computation comes from `sims_core`; see `app.document`."""
