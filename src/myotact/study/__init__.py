"""myotact.study"""
