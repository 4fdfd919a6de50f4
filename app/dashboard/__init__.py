"""The TrenchNav browser dashboard (viser): `AppState` holds the state, `server.Dashboard` the views."""
