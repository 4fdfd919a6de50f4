"""The dashboard's panels: each a small class built from a `PanelContext` (app/dashboard/context.py).

`MapPanel` (map.py), `PlanningPanel` (planning.py) and `ParametersPanel` (parameters.py) live here; the
Playback and Crossing panels are `app.dashboard.playback_view.PlaybackPanel` and
`app.dashboard.crossing_view.CrossingPanel`. `app.dashboard.server` composes them into tabs.
"""
