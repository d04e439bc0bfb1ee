"""The study layer: study files, designs, the chunked runner, the store and the analyses."""
