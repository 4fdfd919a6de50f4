"""TrenchNav's pure algorithms: maps, global planners, local planners, crossing. Imports no UI code."""
