"""myotact.runtime"""
