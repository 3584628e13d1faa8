"""The project's documentation; :mod:`docs.build` builds its generated documents (run from a clone's root)."""
