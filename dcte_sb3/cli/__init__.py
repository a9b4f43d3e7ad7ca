"""Command-line entry points: ``run`` (``dcte-run``, the Hydra app), ``report``
(``dcte-report``), ``track`` (``dcte-track``), ``status`` (their exit statuses),
``config_errors`` (Hydra's config errors as one line) and ``config_reference`` (the generated
``docs/configuration.md``)."""
