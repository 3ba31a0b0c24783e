"""myotact.bench"""
