"""Many-run studies (realism, off-oracle, campaigns, the paper's experiments), their engine
and figures.
"""
