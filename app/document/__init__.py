"""One open walk: `model.Document` and its parts, each a module beside it: `categories`
(colours, names, which viewpoint holds which), `changes` (what a settings change recomputes;
its undo command), `floorplan` (the plan under the route), `images` (the composite,
thumbnails and photos, upright), `jobs` (opening and recomputing on the thread pool) and
`problems` (the Problems panel's rows).

The package imports nothing itself, so a part can be imported (by live capture, sessions,
the report) without bringing in the model, which imports them.
"""
