"""Self-contained HTML pages that replay a mission, a comparison or a sweep.

:func:`mission_page`, :func:`compare_page` and :func:`sweep_page` return one HTML
string each (the CLI writes it): inline CSS and JavaScript (a small hand-written
SVG renderer shipped as package data in ``viewer/static``), the result JSON embedded
once as ``<script type="application/json" id="mission-data">``, and no network fetch
of any kind. See docs/viewer.md.
"""

from .page import compare_page, embed_json, mission_page, scene_dict, sweep_page

__all__ = ["mission_page", "compare_page", "sweep_page", "scene_dict", "embed_json"]
