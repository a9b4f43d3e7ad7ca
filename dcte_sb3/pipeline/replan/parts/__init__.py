"""Stage 3's parts: each heuristic that shapes an attempt, one module each, with the assist it
records. All but ``rests`` need the area search (``search_areas``)."""
