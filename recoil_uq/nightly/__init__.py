"""The nightly layer: the suite of studies run each night, its history and drift flags."""
