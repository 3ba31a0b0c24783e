"""myotact.control"""
