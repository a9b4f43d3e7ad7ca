"""What runs write and how runs are compared.

One run: ``results`` (``result.json``), ``plot`` (``plan.png``), ``animation`` (``plan.gif``),
``summary`` (the console table). ``dcte-report``: ``runs`` (the runs under some directories),
``labels`` (what tells pipelines apart), ``tables``, ``figures`` and ``html`` (``report.html``).
"""
