"""The report layer: figures and HTML pages made from stored study results."""
