"""The figures of P2, one module per figure: plot data from artifacts, then a pure drawing."""
