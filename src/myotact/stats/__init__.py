"""myotact.stats"""
