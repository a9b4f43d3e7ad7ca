"""Command-line entry points: ``run`` (``dcte-run``, the Hydra app), ``report``
(``dcte-report``), ``track`` (``dcte-track``), ``pretrain`` (``dcte-pretrain``, the resolver's
training), ``status`` (their exit statuses),
``config_errors`` (Hydra's config errors as one line) and ``config_reference`` (the generated
``docs/configuration.md``)."""
