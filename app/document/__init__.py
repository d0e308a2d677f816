"""One open walk (`Document`, in `model`) and its parts, each a module beside it:
`categories` (colours, names, which viewpoint holds which), `changes` (what a settings change
recomputes; its undo command), `floorplan` (the plan under the route), `images` (the composite,
thumbnails and photos, upright), `jobs` (opening and recomputing on the thread pool) and
`problems` (the Problems panel's rows)."""
from .model import Document

__all__ = ["Document"]
