"""One table across paradigms: models of P1 and P2 scored on the same recordings with the same
metrics, beside each recording's split-half ceiling and untrained networks."""
