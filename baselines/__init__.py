"""Training, evaluation and imitation scripts built on the public API: each runs as ``python baselines/NAME.py``
(``--help`` lists its flags) and has an entry-point function for tests and scripts (``main(argv)``; ``train.py``:
``train(parse(argv))``; ``evaluate_controllers.py``: ``run(...)``)."""
